"""Grades a folder of submissions against shadediff's reference render of one scene, into one
table: OUT/grades.csv and OUT/grades.html, best first.

    PYTHONPATH=build/cli python3 examples/grade.py SCENE SUBMISSIONS --out OUT
        [--shading exact|phong|gouraud|flat] [--fail-on 'mae > 0.01' ...] [--warn-on ...]

A submission is an image (.exr, .png, .jpg, .tif: any format shadediff reads; .npy: a float32
array (height, width, 3 or 4), linear, row 0 at the top) or a Python script (.py), run as
`python3 SCRIPT --scene SCENE --output FILE.npy` (60 s at most) that must write such an array.
Every image must have the scene's size. The table has, per submission: the rank (by verdict: PASS,
not judged, WARN, FAIL; then by FLIP, then MAE; a submission that could not be graded comes last), the verdict of the conditions, mae, rmse,
psnr, ssim, flip, max_abs, p99, and the highlights it lost: `highlight_loss`, the fraction of the
reference's specular energy missing in the highlight pixels (where the reference's specular
luminance is at least --highlight-threshold of its largest), and `highlight_mae` there."""
import argparse
import csv
import html
import os
import subprocess
import sys
import tempfile

import numpy as np

import shadediff

IMAGES = {".exr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".hdr", ".bmp", ".tga"}
COLUMNS = ["rank", "submission", "verdict", "mae", "rmse", "psnr", "ssim", "flip", "max_abs", "p99",
           "highlight_loss", "highlight_mae", "problem"]
LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)


def submission_image(path, scene_path, folder):
    """The submission's picture: an Image or array shadediff.compare takes."""
    ext = os.path.splitext(path)[1].lower()
    if ext == ".npy":
        return np.load(path)
    if ext == ".py":
        out = os.path.join(folder, os.path.basename(path) + ".npy")
        r = subprocess.run([sys.executable, path, "--scene", scene_path, "--output", out],
                           capture_output=True, text=True, timeout=60)
        if r.returncode != 0 or not os.path.exists(out):
            last = (r.stderr.strip().splitlines() or ["no output"])[-1]
            raise RuntimeError(f"the script exited {r.returncode}: {last}")
        return np.load(out)
    return shadediff.read_image(path)


def grade(ref, highlight, test, fail_on, warn_on):
    report = shadediff.compare(ref, test, fail_on=fail_on, warn_on=warn_on, maps=False)
    row = {"verdict": report["verdict"]}
    row.update({k: report["metrics"].get(k) for k in ("mae", "rmse", "psnr", "ssim", "flip", "max_abs", "p99")})
    if highlight.any():
        there = shadediff.compare(ref, test, mask_image=highlight, metrics="mae", maps=False)
        row["highlight_mae"] = there["metrics"]["mae"]
        test_rgb = (test.pixels if isinstance(test, shadediff.Image) else np.asarray(test, np.float32))[..., :3]
        ref_rgb = ref["color"][..., :3]
        lost = np.maximum((ref_rgb - test_rgb) @ LUMA, 0)[highlight > 0].sum()
        energy = (ref["specular"] @ LUMA)[highlight > 0].sum()
        row["highlight_loss"] = float(min(lost / energy, 1.0))
    return row


def write_html(rows, path, scene_path, shading):
    def cell(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return html.escape("" if v is None else str(v))
    head = "".join(f"<th>{c}</th>" for c in COLUMNS)
    body = "\n".join("<tr class='%s'>%s</tr>" % (html.escape(str(r.get("verdict", ""))).lower(),
                                                 "".join(f"<td>{cell(r.get(c))}</td>" for c in COLUMNS)) for r in rows)
    with open(path, "w") as f:
        f.write(f"""<!doctype html><meta charset="utf-8"><title>Grades: {html.escape(scene_path)}</title>
<style>body{{font-family:sans-serif}} td,th{{padding:2px 8px;text-align:right}} td:nth-child(2){{text-align:left}}
tr.fail{{background:#fdd}} tr.warn{{background:#ffd}} tr.pass{{background:#dfd}}</style>
<h1>Grades against the {html.escape(shading)} reference of {html.escape(scene_path)}</h1>
<table><tr>{head}</tr>
{body}
</table>
""")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("submissions")
    ap.add_argument("--out", required=True)
    ap.add_argument("--shading", default="exact")
    ap.add_argument("--fail-on", action="append", default=[])
    ap.add_argument("--warn-on", action="append", default=[])
    ap.add_argument("--highlight-threshold", type=float, default=0.1)
    args = ap.parse_args()
    try:
        scene = shadediff.load_scene(args.scene)
        ref = shadediff.ray(scene, shading=args.shading)
    except shadediff.Error as e:
        print(f"grade.py: {e}", file=sys.stderr)
        return e.exit_code
    spec = ref["specular"] @ LUMA
    highlight = (spec >= args.highlight_threshold * spec.max()).astype(np.float32) if spec.max() > 0 else spec * 0
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name in sorted(os.listdir(args.submissions)):
            path = os.path.join(args.submissions, name)
            ext = os.path.splitext(name)[1].lower()
            if not os.path.isfile(path) or ext not in IMAGES | {".npy", ".py"}:
                continue
            row = {"submission": name}
            try:
                row.update(grade(ref, highlight, submission_image(path, args.scene, folder), args.fail_on, args.warn_on))
            except (shadediff.Error, RuntimeError, ValueError, OSError, subprocess.TimeoutExpired) as e:
                row.update(verdict="ERROR", problem=str(e))
            rows.append(row)
    order = {"PASS": 0, "NOT_JUDGED": 1, "WARN": 2, "FAIL": 3}
    graded = sorted((r for r in rows if r["verdict"] != "ERROR"), key=lambda r: (order[r["verdict"]], r["flip"], r["mae"]))
    rows = graded + [r for r in rows if r["verdict"] == "ERROR"]
    for i, r in enumerate(rows, 1):
        r["rank"] = i
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "grades.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in COLUMNS})
    write_html(rows, os.path.join(args.out, "grades.html"), args.scene, args.shading)
    print(f"grade.py: {len(rows)} submissions graded into {args.out}/grades.csv and grades.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
