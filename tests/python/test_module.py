# The module against the command line: the same pixels, the same report, the same errors; no copy
# where numpy can view ours, and no growth of the process over repeated renders.
import json
import os

import numpy as np
import pytest

import shadediff

W, H = 64, 48


def assert_same_layers(mine, theirs):
    """Every layer bit for bit (an EXR file stores its layers in name order; each keeps its channels)."""
    assert sorted(mine.layers) == sorted(theirs.layers) and sorted(mine.channels) == sorted(theirs.channels)
    for layer in mine.layers:
        assert mine[layer].tobytes() == theirs[layer].tobytes(), layer


def test_ray_arrays_equal_the_cli_exr_bit_for_bit(cli, scenes, tmp_path):
    scene = os.path.join(scenes, "default.json")
    out = tmp_path / "ref.exr"
    r = cli("ray", scene, "-o", out, "--width", W, "--height", H)
    assert r.returncode == 0, r.stderr
    mine = shadediff.ray(shadediff.load_scene(scene), width=W, height=H)
    theirs = shadediff.read_image(out)
    assert mine.pixels.dtype == np.float32 and mine.pixels.shape == (H, W, len(mine.channels))
    assert_same_layers(mine, theirs)
    # The comparator agrees: nothing differs anywhere.
    report = shadediff.compare(theirs, mine)
    assert report["metrics"]["max_abs"] == 0


def test_raster_arrays_equal_the_cli_exr_bit_for_bit(cli, scenes, tmp_path):
    scene = os.path.join(scenes, "default.json")
    out = tmp_path / "gouraud.exr"
    r = cli("raster", scene, "-o", out, "--shading", "gouraud", "--width", W, "--height", H, "--backend", "egl")
    assert r.returncode == 0, r.stderr
    mine = shadediff.raster(scene, shading="gouraud", width=W, height=H)
    theirs = shadediff.read_image(out)
    assert_same_layers(mine, theirs)


def test_layers_are_views_of_one_buffer_that_outlive_the_image(scenes):
    img = shadediff.ray(os.path.join(scenes, "default.json"), width=W, height=H)
    pixels = img.pixels
    spec = img["specular"]
    assert spec.shape == (H, W, 3) and img["depth"].shape == (H, W) and img["color"].shape == (H, W, 4)
    assert np.shares_memory(pixels, spec) and not spec.flags.owndata
    first = img.channels.index("specular.R")
    expected = pixels[:, :, first:first + 3].copy()
    del img, pixels
    assert np.array_equal(spec, expected)  # the capsule keeps the buffer alive
    # The total is the sum of its parts (docs/shading-model.md), read through the views.
    img = shadediff.ray(os.path.join(scenes, "default.json"), width=W, height=H)
    parts = img["ambient"] + img["diffuse"] + img["specular"] + img["emission"]
    covered = img["object"] > 0
    assert np.abs(img["color"][..., :3] - parts)[covered].max() < 1e-5


def test_compare_equals_compare_json(cli, scenes, tmp_path):
    scene = os.path.join(scenes, "default.json")
    ref, test, js = tmp_path / "ref.exr", tmp_path / "gouraud.exr", tmp_path / "report.json"
    assert cli("ray", scene, "-o", ref, "--width", W, "--height", H).returncode == 0
    assert cli("raster", scene, "-o", test, "--shading", "gouraud", "--width", W, "--height", H).returncode == 0
    conditions = ["--fail-on", "specular_loss > 0.5", "--warn-on", "mae > 0.001"]
    r = cli("compare", ref, test, "--mask", "interior", *conditions, "--json", js)
    assert r.returncode == 1, r.stdout + r.stderr  # Gouraud loses the highlight
    expected = json.loads(js.read_text())
    got = shadediff.compare(str(ref), str(test), mask="interior", fail_on=["specular_loss > 0.5"],
                            warn_on=["mae > 0.001"])
    maps = got.pop("maps")
    assert got == expected
    assert got["verdict"] == "FAIL"
    assert maps["error"].shape == (H, W) and maps["specular_lost"].shape == (H, W)
    # Images in memory give the same numbers as the files they were written to.
    mem = shadediff.compare(shadediff.ray(scene, width=W, height=H),
                            shadediff.raster(scene, shading="gouraud", width=W, height=H), mask="interior",
                            fail_on=["specular_loss > 0.5"], warn_on=["mae > 0.001"], maps=False)
    for key in ("reference", "test"):
        mem.pop(key), expected.pop(key)
    assert mem == expected


def test_arrays_compare_as_files_do(cli, tmp_path):
    rng = np.random.default_rng(7)
    a = rng.random((H, W, 3), dtype=np.float32)
    b = (a + rng.normal(0, 0.01, a.shape)).astype(np.float32)
    report = shadediff.compare(a, b, metrics="mae,rmse,max_abs")
    assert report["metrics"]["mae"] == pytest.approx(np.abs(b - a).mean(), rel=1e-6)
    assert report["metrics"]["max_abs"] == pytest.approx(np.abs(b - a).max(), rel=1e-7)


def cli_message(result):
    lines = result.stderr.strip().splitlines()
    assert lines and lines[-1].startswith("shadediff: error: "), result.stderr
    return lines[-1][len("shadediff: error: "):]


def test_errors_raise_the_cli_message_and_class(cli, scenes, tmp_path):
    missing = tmp_path / "missing.json"
    r = cli("info", missing)
    assert r.returncode == 2
    with pytest.raises(shadediff.InputError) as e:
        shadediff.load_scene(str(missing))
    assert str(e.value) == cli_message(r) and e.value.exit_code == 2
    assert isinstance(e.value, shadediff.Error)

    bad = tmp_path / "bad.json"
    bad.write_text('{ "image": { "widht": 64 } }')
    r = cli("info", bad)
    with pytest.raises(shadediff.InputError) as e:
        shadediff.load_scene(str(bad))
    assert str(e.value) == cli_message(r) and "width" in str(e.value)

    scene = os.path.join(scenes, "default.json")
    out = tmp_path / "no-such-folder" / "scene.obj"
    r = cli("export", scene, "-o", out)
    assert r.returncode == 3, r.stderr
    with pytest.raises(shadediff.EnvironmentError) as e:
        shadediff.export(scene, str(out))
    assert str(e.value) == cli_message(r) and e.value.exit_code == 3

    with pytest.raises(shadediff.InputError, match="perfect square"):
        shadediff.ray(scene, spp=3, width=W, height=H)
    with pytest.raises(shadediff.InputError, match="fail_on"):
        shadediff.compare(np.zeros((4, 4, 3)), np.zeros((4, 4, 3)), fail_on=["mae >> 1"])
    with pytest.raises(shadediff.InputError, match="scope"):
        shadediff.compare(np.zeros((4, 4, 3)), np.zeros((4, 4, 3)), fail_on=["ref: mae > 1"])
    with pytest.raises(shadediff.InputError, match="no layer 'specular'"):
        shadediff.image(np.zeros((4, 4, 3), np.float32))["specular"]


def test_render_settings_name_the_keyword_in_the_cli_words(cli, scenes, tmp_path):
    """One check per rule (core/limits.h): the message is the command line's with the keyword for
    the option; ints only (True is not one sample)."""
    scene = os.path.join(scenes, "default.json")
    for kw, value, command in [("spp", 3, "ray"), ("width", 0, "ray"), ("height", 16385, "ray"),
                               ("threads", -1, "ray"), ("msaa", 0, "raster"), ("width", 0, "raster")]:
        r = cli(command, scene, "-o", tmp_path / "o.png", "--" + kw, value)
        assert r.returncode == 2, r.stderr
        with pytest.raises(shadediff.InputError) as e:
            getattr(shadediff, command)(scene, **{kw: value})
        assert "--" + str(e.value) == cli_message(r) and str(e.value).startswith(f"{kw} {value}: must be "), kw
    r = cli("raster", scene, "-o", tmp_path / "o.png", "--backend", "vulkan")
    with pytest.raises(shadediff.InputError) as e:
        shadediff.raster(scene, backend="vulkan")
    assert r.returncode == 2 and "--" + str(e.value) == cli_message(r), r.stderr
    s = shadediff.load_scene(scene)
    with pytest.raises(shadediff.InputError, match="^height 0: must be from 1 to 16384$"):
        s.resized(W, 0)
    for command, kw, value in [("ray", "spp", True), ("ray", "width", False), ("ray", "height", np.bool_(True)),
                               ("ray", "threads", True), ("raster", "msaa", True), ("ray", "spp", 4.0),
                               ("raster", "msaa", "4")]:
        with pytest.raises(TypeError, match=f"^{kw}: expected an int, not {type(value).__name__}$"):
            getattr(shadediff, command)(scene, **{kw: value})
    with pytest.raises(TypeError, match="^width: expected an int, not NoneType$"):
        s.resized(None, H)
    img = shadediff.ray(s, spp=np.int64(1), width=np.int32(W), height=H, threads=np.uint8(1))  # numpy ints are ints
    assert (img.width, img.height) == (W, H)


def test_camera_matrices_are_the_info_json_ones(scenes):
    s = shadediff.load_scene(os.path.join(scenes, "default.json"))
    cam = s["camera"]
    # info --json stores column-major (as GL); the arrays are indexed [row, column].
    assert np.array_equal(s.view, np.array(cam["view_from_world"], dtype=np.float32).reshape(4, 4).T)
    assert np.array_equal(s.projection, np.array(cam["clip_from_view"], dtype=np.float32).reshape(4, 4).T)
    # The eye maps to the view-space origin and the target onto the -z axis.
    eye = s.view @ np.array([*cam["eye"], 1], dtype=np.float32)
    assert np.allclose(eye[:3], 0, atol=1e-5)


def test_export_writes_what_the_cli_writes(cli, scenes, tmp_path):
    scene = os.path.join(scenes, "default.json")
    assert cli("export", scene, "-o", tmp_path / "cli.obj").returncode == 0
    shadediff.export(shadediff.load_scene(scene), str(tmp_path / "py.obj"))
    cli_obj = (tmp_path / "cli.obj").read_text().replace("cli.mtl", "X")
    py_obj = (tmp_path / "py.obj").read_text().replace("py.mtl", "X")
    assert cli_obj == py_obj


def rss_pages():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1])


def test_rendering_100_times_does_not_grow_the_process(scenes):
    scene = shadediff.load_scene(os.path.join(scenes, "default.json"))
    for _ in range(10):  # allocator pools and Embree's threads settle first
        shadediff.ray(scene, width=32, height=32)["color"].sum()
    before = rss_pages()
    for _ in range(100):
        img = shadediff.ray(scene, width=32, height=32)
        view = img["specular"]
        shadediff.compare(img, img, metrics="mae")
        del img, view
    grown = (rss_pages() - before) * os.sysconf("SC_PAGE_SIZE")
    # One 32x32 render is ~100 kB; a leak of it per round would be ~10 MB.
    assert grown < 4 * 1024 * 1024, f"RSS grew by {grown} bytes over 100 renders"


def test_load_scene_is_info_json(cli, scenes):
    for name in ("default.json", "textured-quad.json"):
        path = os.path.join(scenes, name)
        r = cli("info", path, "--json")
        assert r.returncode == 0, r.stderr
        s = shadediff.load_scene(path)
        assert s.info == json.loads(r.stdout)
        assert s["lights"] == s.info["lights"] and (s.width, s.height) == (s.info["image"]["width"], s.info["image"]["height"])
    small = s.resized(40, 30)
    assert small["image"]["width"] == 40 and small["camera"]["aspect"] == pytest.approx(40 / 30)


def test_bytes_that_are_not_utf8_are_escaped_in_the_message(exe, tmp_path):
    import subprocess
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"\xff\xfe{}")
    with pytest.raises(shadediff.InputError) as e:
        shadediff.load_scene(bad)
    assert str(bad) in str(e.value) and "\\xff" in str(e.value)
    # The CLI's line, its raw bytes escaped the same way.
    line = subprocess.run([exe, "info", str(bad)], capture_output=True).stderr.decode("utf-8", "backslashreplace")
    assert line.strip() == "shadediff: error: " + str(e.value)
    # A file name that is not UTF-8 shows too.
    name = os.fsencode(str(tmp_path)) + b"/\xff\xfe.json"
    with pytest.raises(shadediff.InputError) as e:
        shadediff.load_scene(name)
    assert "\\xff\\xfe.json" in str(e.value)


def test_arguments_of_the_wrong_type_are_type_errors_and_paths_are_path_like(scenes, tmp_path, monkeypatch):
    import pathlib
    monkeypatch.chdir(tmp_path)
    (tmp_path / "None").write_text("{}")  # never loaded as the scene None
    for call in (lambda: shadediff.ray(None), lambda: shadediff.load_scene(None), lambda: shadediff.read_image(5)):
        with pytest.raises(TypeError, match="not (NoneType|int)"):
            call()
    scene = shadediff.load_scene(pathlib.Path(scenes) / "default.json").resized(16, 12)
    img = shadediff.ray(scene)
    with pytest.raises(TypeError, match="not list"):
        shadediff.compare(img, np.array(img["color"]).tolist())
    # metrics and conditions: one string or a list, alike.
    a = shadediff.compare(img, img, metrics=["mae", "flip"], fail_on="mae > 0.1", maps=False)
    b = shadediff.compare(img, img, metrics="mae,flip", fail_on=["mae > 0.1"], maps=False)
    assert a == b and a["verdict"] == "PASS" and set(a["metrics"]) >= {"mae", "flip"}


def test_ctrl_c_stops_a_long_render(scenes):
    import signal
    import subprocess
    import sys
    # A render of minutes (1024 x 1024, 1024 samples a pixel); Ctrl-C must end it, not wait for it.
    child = subprocess.Popen([sys.executable, "-c", f"""
import signal, sys, shadediff
signal.signal(signal.SIGINT, signal.default_int_handler)
scene = shadediff.load_scene({os.path.join(scenes, 'default.json')!r})
print('rendering', flush=True)
try:
    shadediff.ray(scene, width=1024, height=1024, spp=1024)
    print('finished')
except KeyboardInterrupt:
    print('interrupted')
"""], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "rendering"
        import time
        time.sleep(1)  # into the render
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=60)
    finally:
        child.kill()
    assert out.strip() == "interrupted" and child.returncode == 0
