# The PyOpenGL examples pass their own grading and their deliberately wrong variants fail where they
# should; grade.py ranks five submissions with injected faults in the order of their faults.
import csv
import os
import subprocess
import sys

import numpy as np

import shadediff


def source(*parts):
    return os.path.join(os.environ["SHADEDIFF_SOURCE_DIR"], *parts)


def run(script, *args):
    env = dict(os.environ, PYOPENGL_PLATFORM="egl", EGL_PLATFORM="surfaceless")
    env.pop("DISPLAY", None)
    return subprocess.run([sys.executable, script, *args], capture_output=True, text=True, timeout=120, env=env)


def test_textured_quad_agrees_for_every_wrap_mode_and_filter():
    r = run(source("examples", "pyopengl", "textured_quad.py"))
    assert r.returncode == 0, r.stdout + r.stderr
    lines = [l for l in r.stdout.splitlines() if " PASS " in l]
    assert len(lines) == 8, r.stdout
    assert "0 of 8 cases failed" in r.stdout


def test_textured_quad_with_swapped_uvs_fails_every_case():
    r = run(source("examples", "pyopengl", "textured_quad.py"), "--wrong")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "8 of 8 cases failed" in r.stdout, r.stdout


def test_lighting_phong_and_gouraud_agree():
    for shading in ("phong", "gouraud"):
        r = run(source("examples", "pyopengl", "lighting.py"), "--shading", shading)
        assert r.returncode == 0, r.stdout + r.stderr
        assert ": PASS" in r.stdout


def test_lighting_gouraud_where_phong_is_asked_fails_in_the_highlight():
    r = run(source("examples", "pyopengl", "lighting.py"), "--wrong")
    assert r.returncode == 1, r.stdout + r.stderr
    assert ": FAIL" in r.stdout and "in the highlight" in r.stdout, r.stdout


def test_grade_ranks_submissions_as_their_faults_predict(tmp_path):
    scene_path = source("scenes", "default.json")
    scene = shadediff.load_scene(scene_path).resized(96, 72)
    small = tmp_path / "scene.json"
    # The scene at a small size: the same file with the image size the submissions have.
    text = open(scene_path).read().replace('"width": 640, "height": 480', '"width": 96, "height": 72')
    assert text != open(scene_path).read()
    small.write_text(text)
    ref = shadediff.ray(scene, shading="phong")  # the rasterizer's Phong agrees with it to ~1e-5
    color = np.array(ref["color"])
    subs = tmp_path / "subs"
    subs.mkdir()
    rng = np.random.default_rng(1)
    # Faults by growing severity: the rasterizer's Phong (the noise floor), noise, no highlight,
    # half the light, nothing drawn; and one that cannot be graded (wrong size).
    np.save(subs / "a_raster.npy", np.array(shadediff.raster(scene, shading="phong")["color"]))
    np.save(subs / "b_noise.npy", (color + rng.normal(0, 0.003, color.shape)).astype(np.float32))
    np.save(subs / "c_no_highlight.npy", (color - np.dstack([ref["specular"], np.zeros((72, 96))])).astype(np.float32))
    np.save(subs / "d_half.npy", (color * 0.5).astype(np.float32))
    np.save(subs / "e_black.npy", np.zeros_like(color))
    np.save(subs / "f_size.npy", np.zeros((10, 10, 3), np.float32))
    # A script submission: draws the scene it is given (here with our rasterizer) into --output.
    (subs / "g_script.py").write_text(
        "import argparse, numpy as np, shadediff\n"
        "ap = argparse.ArgumentParser(); ap.add_argument('--scene'); ap.add_argument('--output')\n"
        "a = ap.parse_args()\n"
        "np.save(a.output, np.array(shadediff.raster(a.scene, shading='phong')['color']))\n")
    out = tmp_path / "out"
    # A teacher's tolerance: no pixel off by more than 0.1 (noise passes; a lost highlight fails).
    r = run(source("examples", "grade.py"), str(small), str(subs), "--out", str(out), "--shading", "phong",
            "--fail-on", "max_abs > 0.1")
    assert r.returncode == 1, r.stdout + r.stderr  # the table is written; one submission is an ERROR row
    rows = list(csv.DictReader(open(out / "grades.csv")))
    assert [row["submission"] for row in rows] == ["a_raster.npy", "g_script.py", "b_noise.npy",
                                                   "c_no_highlight.npy", "d_half.npy", "e_black.npy",
                                                   "f_size.npy"]
    loss = {row["submission"]: row["highlight_loss"] for row in rows}
    assert float(loss["a_raster.npy"]) < 0.01 and float(loss["c_no_highlight.npy"]) > 0.99
    assert float(loss["e_black.npy"]) == 1.0
    assert [row["verdict"] for row in rows] == ["PASS", "PASS", "PASS", "FAIL", "FAIL", "FAIL", "ERROR"]
    assert rows[-1]["verdict"] == "ERROR" and "f_size.npy is 10x10, the scene's reference is 96x72" in rows[-1]["problem"]
    page = (out / "grades.html").read_text()
    assert page.count("<tr class=") == 7 and "c_no_highlight.npy" in page


def small_scene(tmp_path):
    """scenes/default.json at 96 x 72, as a file, and its Phong reference."""
    scene_path = source("scenes", "default.json")
    text = open(scene_path).read().replace('"width": 640, "height": 480', '"width": 96, "height": 72')
    assert text != open(scene_path).read()
    small = tmp_path / "scene.json"
    small.write_text(text)
    return small, shadediff.ray(shadediff.load_scene(small), shading="phong")


def grade(*args):
    return run(source("examples", "grade.py"), *map(str, args))


def srgb_png(path, linear):
    from PIL import Image
    c = np.clip(linear[..., :3], 0, 1)
    codes = np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)
    Image.fromarray(np.round(codes * 255).astype(np.uint8)).save(path)


def test_grade_lists_every_entry_and_survives_a_nan_submission(tmp_path):
    small, ref = small_scene(tmp_path)
    color = np.array(ref["color"])
    no_highlight = color[..., :3] - ref["specular"]
    subs = tmp_path / "subs"
    subs.mkdir()
    np.save(subs / "a_good.npy", color)
    np.save(subs / "b_nan.npy", np.full(color.shape, np.nan, np.float32))
    np.save(subs / "c_no_highlight.npy", no_highlight.astype(np.float32))
    srgb_png(subs / "d_no_highlight.png", no_highlight)  # the same picture, sRGB-encoded in 8 bits
    os.mkfifo(subs / "e_fifo.png")
    (subs / "f_dir.png").mkdir()
    os.symlink("/dev/zero", subs / "g_zero.png")
    os.symlink(tmp_path / "missing", subs / "h_broken.png")
    (subs / "i_notes.txt").write_text("hello")
    out = tmp_path / "out"
    r = grade(small, subs, "--out", out, "--shading", "phong", "--fail-on", "max_abs > 0.1",
              "--fail-on", "highlight_loss > 0.5")
    assert r.returncode == 1, r.stdout + r.stderr
    rows = {row["submission"]: row for row in csv.DictReader(open(out / "grades.csv"))}
    assert len(rows) == 9
    assert rows["a_good.npy"]["rank"] == "1" and rows["a_good.npy"]["verdict"] == "PASS"
    assert rows["b_nan.npy"]["verdict"] == "FAIL" and "not finite" in rows["b_nan.npy"]["problem"]
    # The PNG is decoded to linear: its loss is the float array's (about 1), not half of it.
    assert float(rows["c_no_highlight.npy"]["highlight_loss"]) > 0.95
    assert abs(float(rows["d_no_highlight.png"]["highlight_loss"]) -
               float(rows["c_no_highlight.npy"]["highlight_loss"])) < 0.02
    assert rows["d_no_highlight.png"]["verdict"] == "FAIL" and "highlight_loss > 0.5" in rows["d_no_highlight.png"]["problem"]
    for name, why in (("e_fifo.png", "a FIFO"), ("f_dir.png", "a folder"), ("g_zero.png", "a device"),
                      ("h_broken.png", "a broken link"), ("i_notes.txt", "extension '.txt'")):
        assert rows[name]["verdict"] == "ERROR" and why in rows[name]["problem"], (name, rows[name])
    assert [int(rows[n]["rank"]) for n in ("e_fifo.png", "i_notes.txt")] == [5, 9]


def test_grade_refuses_bad_outputs_and_conditions_before_grading(tmp_path):
    small, ref = small_scene(tmp_path)
    subs = tmp_path / "subs"
    subs.mkdir()
    empty = tmp_path / "empty"
    empty.mkdir()
    np.save(subs / "a.npy", np.array(ref["color"]))
    before = small.read_bytes()
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(small, out / "grades.csv")  # an output linking onto the scene
    cases = [
        (["--out", out], f"{out / 'grades.csv'}: is (or links to) an input"),
        (["--out", subs / "a.npy"], "exists and is not a folder"),
        (["--out", tmp_path / "o2", "--fail-on", "specular_loss > 0.2"], "(submissions have only colour)"),
    ]
    for extra, message in cases:
        r = grade(small, subs, *extra)
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.splitlines()) == 1, (extra, r.stderr)
    assert "Exit codes: 0" in grade("--help").stdout  # the whole description, not its first line
    r = grade(small, empty, "--out", tmp_path / "o3")
    assert r.returncode == 2 and "no submissions" in r.stderr, r.stderr
    assert small.read_bytes() == before and not (tmp_path / "o2").exists()
    # A link to something else is replaced by the new table, not written through.
    other = tmp_path / "other.txt"
    other.write_text("keep")
    os.unlink(out / "grades.csv")
    os.symlink(other, out / "grades.csv")
    r = grade(small, subs, "--out", out, "--fail-on", "max_abs > 0.5")
    assert r.returncode == 0, r.stderr
    assert other.read_text() == "keep" and not os.path.islink(out / "grades.csv")
    assert "a.npy" in (out / "grades.csv").read_text()


def test_examples_report_bad_input_and_no_gl_in_one_line(tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    lighting = source("examples", "pyopengl", "lighting.py")
    for scene, message in ((tmp_path / "missing.json", "scene file not found"), (fifo, "it is a FIFO")):
        r = run(lighting, "--scene", str(scene))
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr
    r = run(source("examples", "pyopengl", "textured_quad.py"), "--scene", str(fifo))
    assert r.returncode == 2 and "it is a FIFO" in r.stderr, r.stderr
    # No EGL vendor library: an environment problem, exit 3 (not 1, "the shader is wrong").
    env = dict(os.environ, PYOPENGL_PLATFORM="egl", EGL_PLATFORM="surfaceless",
               __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "none.json"))
    r = subprocess.run([sys.executable, lighting], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 3 and "no headless OpenGL 3.3 context" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr
