"""Grades a folder of submissions against shadediff's reference render of one scene, into one
table: OUT/grades.csv and OUT/grades.html, best first.

    PYTHONPATH=build/cli /usr/bin/python3 examples/grade.py SCENE SUBMISSIONS --out OUT
        [--shading exact|phong|gouraud|flat] [--fail-on 'mae > 0.01' ...] [--warn-on ...]

The reference is shadediff.ray(SCENE, shading=--shading) (default exact); the metrics are over
every pixel (mask all). Every entry of SUBMISSIONS (but names starting with '.') gets a row. A
submission is an image (.exr, .png, .jpg, .tif: any format shadediff reads; 8-bit files are
sRGB-encoded and decoded to linear first; .npy: a float32 array (height, width, 3 or 4), linear,
row 0 at the top; uint8 .npy arrays are sRGB codes) or a Python script (.py), run as
`python3 SCRIPT --scene SCENE --output FILE.npy` (60 s at most) that must write such an array.
Every image must have the scene's size; anything else (another extension, a folder, a FIFO, a
broken link, an unreadable file) is an ERROR row with the reason. The table has, per submission:
the rank (by verdict: PASS, NOT_JUDGED, WARN, FAIL; then by FLIP, then MAE, missing or non-finite
numbers last; ERROR rows last), the verdict of the conditions, mae, rmse, psnr, ssim, flip,
max_abs, p99, and the highlights it lost: `highlight_loss`, the fraction of the reference's
specular energy missing in the highlight pixels (where the reference's specular luminance is at
least --highlight-threshold of its largest), and `highlight_mae` there. Without --fail-on or
--warn-on every row is NOT_JUDGED. Conditions are compare's on the colour (submissions carry no
other layer, so specular_loss, diffuse_loss, highlights_missed and coverage_* are refused), plus
`highlight_loss` and `highlight_mae` with > >= < <=.

Exit codes: 0 the table is written and every submission graded (FAIL is a grade); 1 the table is
written but some submissions are ERROR rows; 2 bad input or usage (nothing written); 3 an
environment problem."""
import argparse
import csv
import html
import math
import os
import re
import stat
import subprocess
import sys
import tempfile

import numpy as np

import shadediff

IMAGES = {".exr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".hdr", ".bmp", ".tga"}
COLUMNS = ["rank", "submission", "verdict", "mae", "rmse", "psnr", "ssim", "flip", "max_abs", "p99",
           "highlight_loss", "highlight_mae", "problem"]
LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)
OWN = re.compile(r"^\s*(highlight_loss|highlight_mae)\s*(>=|<=|>|<)\s*([-+0-9.eE]+)\s*$")
TESTS = {">": lambda a, b: a > b, ">=": lambda a, b: a >= b, "<": lambda a, b: a < b, "<=": lambda a, b: a <= b}


class BadInput(Exception):
    """Bad input or usage: one line, exit 2."""


def srgb_to_linear(c):
    c = np.asarray(c, np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def kind_of(path):
    """Why an entry is not a regular file, or None when it is one."""
    try:
        st = os.stat(path)
    except OSError as e:
        return "a broken link" if os.path.islink(path) else f"not readable ({e.strerror})"
    if stat.S_ISREG(st.st_mode):
        return None
    for test, what in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket")):
        if test(st.st_mode):
            return what
    return "not a regular file"


def submission_image(path, scene_path, folder):
    """The submission's colour as a linear float32 array (height, width, 3)."""
    ext = os.path.splitext(path)[1].lower()
    why = kind_of(path)
    if why:
        raise BadInput(f"not a submission: {why}")
    if ext not in IMAGES | {".npy", ".py"}:
        raise BadInput(f"not a submission: extension '{ext}' (images, .npy or .py)")
    if ext == ".py":
        out = os.path.join(folder, os.path.basename(path) + ".npy")
        try:
            r = subprocess.run([sys.executable, path, "--scene", scene_path, "--output", out],
                               capture_output=True, timeout=60)
        except subprocess.TimeoutExpired:
            raise BadInput("the script ran over 60 s") from None
        if r.returncode != 0 or not os.path.exists(out):
            text = (r.stderr or r.stdout).decode("utf-8", "backslashreplace").strip()
            last = (text.splitlines() or ["no output"])[-1]
            raise BadInput(f"the script exited {r.returncode}: {last}")
        path, ext = out, ".npy"
    if ext == ".npy":
        try:
            a = np.load(path, allow_pickle=False)
        except Exception as e:
            raise BadInput(f"not a .npy array ({type(e).__name__})") from None
        if not isinstance(a, np.ndarray):
            raise BadInput("not a .npy array (an .npz archive?)")
        if a.dtype == np.uint8:
            a = srgb_to_linear(a / 255.0)
        elif a.dtype.kind != "f":
            raise BadInput(f"array dtype {a.dtype} (float32 linear or uint8 sRGB)")
    else:
        img = shadediff.read_image(path)
        a = img.pixels if img.linear else srgb_to_linear(img.pixels)
    if a.ndim == 2:
        a = np.dstack([a, a, a])
    if a.ndim != 3 or a.shape[2] not in (1, 3, 4):
        raise BadInput(f"array shape {a.shape} (height, width, 3 or 4)")
    if a.shape[2] == 1:
        a = np.repeat(a, 3, axis=2)
    return np.ascontiguousarray(a[..., :3], np.float32)


def grade(ref, highlight, test, name, fail_on, warn_on, own):
    h, w = ref.height, ref.width
    if test.shape[:2] != (h, w):
        raise BadInput(f"{name} is {test.shape[1]}x{test.shape[0]}, the scene's reference is {w}x{h}")
    report = shadediff.compare(ref, test, fail_on=fail_on, warn_on=warn_on, maps=False)
    row = {"verdict": report["verdict"]}
    row.update({k: report["metrics"].get(k) for k in ("mae", "rmse", "psnr", "ssim", "flip", "max_abs", "p99")})
    bad = int((~np.isfinite(test)).any(axis=2).sum())
    if bad:
        row["problem"] = f"{bad} pixels are not finite"
    if highlight.any():
        there = shadediff.compare(ref, test, mask_image=highlight, metrics="mae", maps=False)
        row["highlight_mae"] = there["metrics"]["mae"]
        lost = np.maximum((ref["color"][..., :3] - test) @ LUMA, 0)[highlight > 0].sum()
        energy = (ref["specular"] @ LUMA)[highlight > 0].sum()
        row["highlight_loss"] = float(min(lost / energy, 1.0)) if np.isfinite(lost) else None
    for text, fail in own:
        metric, op, limit = OWN.match(text).groups()
        v = row.get(metric)
        hit = v is None or not math.isfinite(v) or TESTS[op](v, float(limit))
        if hit:
            row["verdict"] = "FAIL" if fail or row["verdict"] == "FAIL" else "WARN"
            row["problem"] = "; ".join(filter(None, [row.get("problem"), f"{text}: {v}"]))
        elif row["verdict"] == "NOT_JUDGED":
            row["verdict"] = "PASS"
    return row


def number_key(v):
    """Sorts missing and non-finite numbers last."""
    return (1, 0.0) if v is None or not math.isfinite(v) else (0, v)


def html_text(rows, scene_path, shading):
    def cell(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return html.escape("" if v is None else str(v))
    head = "".join(f"<th>{c}</th>" for c in COLUMNS)
    body = "\n".join("<tr class='%s'>%s</tr>" % (html.escape(str(r.get("verdict", ""))).lower(),
                                                 "".join(f"<td>{cell(r.get(c))}</td>" for c in COLUMNS)) for r in rows)
    return f"""<!doctype html><meta charset="utf-8"><title>Grades: {html.escape(scene_path)}</title>
<style>body{{font-family:sans-serif}} td,th{{padding:2px 8px;text-align:right}} td:nth-child(2){{text-align:left}}
tr.fail{{background:#fdd}} tr.warn{{background:#ffd}} tr.pass{{background:#dfd}} tr.error{{background:#ddd}}</style>
<h1>Grades against the {html.escape(shading)} reference of {html.escape(scene_path)}</h1>
<table><tr>{head}</tr>
{body}
</table>
"""


def check_outputs(out, inputs):
    """The two output paths; BadInput when --out is not a folder or an output is an input or special."""
    if os.path.lexists(out) and not os.path.isdir(out):
        raise BadInput(f"--out {out}: exists and is not a folder")
    paths = [os.path.join(out, "grades.csv"), os.path.join(out, "grades.html")]
    real_inputs = {os.path.realpath(p) for p in inputs}
    for p in paths:
        if not os.path.lexists(p):
            continue
        if os.path.realpath(p) in real_inputs:
            raise BadInput(f"{p}: is (or links to) an input; choose another --out")
        why = kind_of(p)
        if why and why != "a broken link":
            raise BadInput(f"{p}: {why}, not a file to replace; choose another --out")
    return paths


def write_atomic(path, text):
    """Writes `text` into a temporary file beside `path`, then renames it over (a link is replaced, not followed)."""
    fd, tmp = tempfile.mkstemp(prefix=".grades-", dir=os.path.dirname(path) or ".")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def csv_text(rows):
    class Buffer:
        def __init__(self):
            self.parts = []

        def write(self, s):
            self.parts.append(s)
    b = Buffer()
    w = csv.DictWriter(b, fieldnames=COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({c: "" if r.get(c) is None else r.get(c) for c in COLUMNS})
    return "".join(b.parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="the scene file the reference is rendered from")
    ap.add_argument("submissions", help="the folder of submissions")
    ap.add_argument("--out", required=True, help="the folder grades.csv and grades.html are written into")
    ap.add_argument("--shading", default="exact", help="the reference's shading mode (default: exact)")
    ap.add_argument("--fail-on", action="append", default=[], metavar="C", help="a failing condition (repeatable)")
    ap.add_argument("--warn-on", action="append", default=[], metavar="C", help="a warning condition (repeatable)")
    ap.add_argument("--highlight-threshold", type=float, default=0.1,
                    help="highlight pixels: reference specular luminance >= this times its largest (default: 0.1)")
    args = ap.parse_args()
    try:
        if not os.path.isdir(args.submissions):
            raise BadInput(f"{args.submissions}: not a folder of submissions")
        names = sorted(n for n in os.listdir(args.submissions) if not n.startswith("."))
        if not names:
            raise BadInput(f"{args.submissions}: no submissions in the folder")
        entries = [os.path.join(args.submissions, n) for n in names]
        outputs = check_outputs(args.out, [args.scene, *entries])
        own = [(c, True) for c in args.fail_on if OWN.match(c)] + [(c, False) for c in args.warn_on if OWN.match(c)]
        fail_on = [c for c in args.fail_on if not OWN.match(c)]
        warn_on = [c for c in args.warn_on if not OWN.match(c)]
        scene = shadediff.load_scene(args.scene)
        # The conditions are the same for every submission: tried once, before the reference is
        # rendered, on a tiny render against a colour-only image.
        probe = shadediff.ray(scene.resized(8, 6), shading=args.shading)
        try:
            shadediff.compare(probe, np.array(probe["color"]), fail_on=fail_on, warn_on=warn_on, maps=False)
        except shadediff.InputError as e:
            why = " (submissions have only colour)" if "layer" in str(e) else ""
            text = str(e).replace("fail_on '", "--fail-on '").replace("warn_on '", "--warn-on '")
            raise BadInput(f"{text}{why}") from None
        ref = shadediff.ray(scene, shading=args.shading)
    except BadInput as e:
        print(f"grade.py: {e}", file=sys.stderr)
        return 2
    except shadediff.Error as e:
        print(f"grade.py: {e}", file=sys.stderr)
        return e.exit_code
    spec = ref["specular"] @ LUMA
    highlight = (spec >= args.highlight_threshold * spec.max()).astype(np.float32) if spec.max() > 0 else spec * 0
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name, path in zip(names, entries):
            row = {"submission": name}
            try:
                row.update(grade(ref, highlight, submission_image(path, args.scene, folder), name, fail_on, warn_on, own))
            except Exception as e:  # one submission's failure is its own row, never the whole run
                row.update(verdict="ERROR", problem=str(e) or type(e).__name__)
            rows.append(row)
    order = {"PASS": 0, "NOT_JUDGED": 1, "WARN": 2, "FAIL": 3}
    graded = sorted((r for r in rows if r["verdict"] != "ERROR"),
                    key=lambda r: (order.get(r["verdict"], 4), number_key(r.get("flip")), number_key(r.get("mae"))))
    errors = [r for r in rows if r["verdict"] == "ERROR"]
    rows = graded + errors
    for i, r in enumerate(rows, 1):
        r["rank"] = i
    try:
        os.makedirs(args.out, exist_ok=True)
        write_atomic(outputs[0], csv_text(rows))
        write_atomic(outputs[1], html_text(rows, args.scene, args.shading))
    except OSError as e:
        print(f"grade.py: {e.filename or args.out}: cannot write ({e.strerror})", file=sys.stderr)
        return 3
    print(f"grade.py: {len(graded)} of {len(rows)} submissions graded into {outputs[0]} and {outputs[1]}"
          + (f"; {len(errors)} could not be graded (ERROR rows)" if errors else ""))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
