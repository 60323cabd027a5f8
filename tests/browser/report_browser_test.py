#!/usr/bin/python3
"""The diff report in a real browser (Debian's chromium, headless, through chromium-driver and
Selenium): one browser session opens report.html from file:// and checks that it loads cleanly,
that hovering shows the EXR's values, and that flicker, swipe, zoom and exposure change the
pixels shown, and that the page's structure holds (unique ids, a direction on every metrics heading,
interior coverage red only where both images trace the same geometry, a labelled swipe slider, no
sideways scrolling at 1200 px). Screenshots go to OUT/screenshots. Usage: report_browser_test.py EXE SCENES OUT
(with the shadediff module on PYTHONPATH). The bench report (tiny-bench.json, two jobs, run as two
shards and merged) is checked for a clean load, its contents links, its plots and the shared theme,
its thumbnails (every job's renders, the merged folder's images those of the shards), and its
inspector: hovering shows the values of `diff`'s EXRs of the same scene at the same size, flicker
and swipe show the job's PNGs."""
import filecmp
import io
import json
import math
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By

import shadediff

failures = []


START = time.time()


def check(ok, what):
    print(f"{time.time() - START:6.2f} " + ("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                 "--force-device-scale-factor=1", "--allow-file-access-from-files=false"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def open_report(driver, html, shots, name, inspector=True):
    driver.get(html.as_uri())
    deadline = time.time() + 30
    while inspector and time.time() < deadline and driver.execute_script("return document.body.dataset.inspector") != "ready":
        time.sleep(0.05)
    if inspector:
        check(driver.execute_script("return document.body.dataset.inspector") == "ready", name + ": inspector ready")
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    check(not errors, name + ": no console errors or failed requests " + repr(errors[:3]))
    for i in range(driver.execute_script("return document.images.length")):  # lazy images load when seen
        driver.execute_script("document.images[arguments[0]].scrollIntoView()", i)
    deadline = time.time() + 10
    while time.time() < deadline and not driver.execute_script("return [...document.images].every(i => i.complete)"):
        time.sleep(0.05)
    broken = driver.execute_script(
        "return [...document.images].filter(i => !i.complete || i.naturalWidth === 0).map(i => i.src)")
    images = driver.execute_script("return document.images.length")
    check((images > 0 or not inspector) and not broken, f"{name}: all {images} images load (broken: {broken[:3]})")
    missing = driver.execute_script(
        "return [...document.querySelectorAll('nav.toc a')].map(a => a.getAttribute('href'))"
        ".filter(h => !h.startsWith('#') || !document.getElementById(h.slice(1)))")
    toc = driver.execute_script("return document.querySelectorAll('nav.toc a').length")
    check(toc >= 3 and not missing, f"{name}: {toc} contents links resolve (missing: {missing})")
    driver.save_screenshot(str(shots / (name + "-page.png")))


def canvas_shot(driver, canvas, shots, name):
    png = canvas.screenshot_as_png
    (shots / (name + ".png")).write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def screen_of(driver, x, y, which="a"):
    """Canvas pixel (in canvas units) of the centre of image pixel (x, y), from the page's view."""
    s = driver.execute_script("return [SD.state.s, SD.state.ox, SD.state.oy]")
    return s[1] + s[0] * (x + 0.5), s[2] + s[0] * (y + 0.5)


def hover(driver, canvas, x, y):
    cx, cy = screen_of(driver, x, y)
    w, h = canvas.size["width"], canvas.size["height"]
    ActionChains(driver).move_to_element_with_offset(canvas, int(cx - w / 2), int(cy - h / 2)).perform()
    deadline = time.time() + 5
    while time.time() < deadline:
        coord = driver.find_element(By.ID, "sd-coord").text
        if coord == f"pixel x {x}, y {y}":
            return True
        time.sleep(0.05)
    return False


def readout(driver):
    """Every cell of the hover readout, by id (ro-a-color, ro-b-depth, ro-d-specular, ...)."""
    return driver.execute_script(
        "const r = {}; for (const c of document.querySelectorAll('#sd-readout td[id]')) r[c.id] = c.textContent; return r")


def close(shown, expected, tol=1e-3):
    return all(abs(a - b) <= tol * max(1.0, abs(b)) for a, b in zip(shown, expected)) and len(shown) == len(expected)


def srgb8(v):
    v = min(max(v, 0.0), 1.0)
    return 255 * (12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055)


def check_hover_values(driver, canvas, who, ref, test, test_name, probes, difference=False, object_name=None):
    """Hovers each probe pixel of image A and checks the readout against the EXRs: every layer of
    both images (and their difference when shown), A's depth and object (named, when given)."""
    height, width = ref["color"].shape[:2]
    obj = ref["object"].reshape(height, width)
    for x, y in probes:
        ok = hover(driver, canvas, x, y)
        check(ok, f"{who}: hovering shows pixel ({x}, {y})")
        if not ok:
            continue
        cells = readout(driver)
        for layer in ("color", "ambient", "diffuse", "specular", "emission"):
            want = {side: [float(v) for v in exr[layer][y, x, :3]] for side, exr in (("a", ref), ("b", test))}
            for side, name in (("a", "reference"), ("b", test_name)):
                shown = [float(v) for v in cells[f"ro-{side}-{layer}"].split()]
                check(close(shown, want[side]), f"{who}: ({x}, {y}) {name} {layer} shown {shown} = EXR {want[side]}")
            if difference:
                shown_d = [float(v) for v in cells["ro-d-" + layer].split()]
                check(close(shown_d, [b - a for a, b in zip(want["a"], want["b"])], 2e-3),
                      f"{who}: ({x}, {y}) {layer} difference shown {shown_d}")
        depth = float(ref["depth"][y, x].reshape(-1)[0])
        check(close([float(cells["ro-a-depth"])], [depth]), f"{who}: ({x}, {y}) depth {depth}")
        object_id = int(obj[y, x])
        shown = cells["ro-a-object"]
        if not object_id:
            ok = shown == "background"
        elif object_name:
            ok = shown == f"{object_name} (id {object_id})"
        else:
            ok = shown.endswith(f"(id {object_id})")
        check(ok, f"{who}: ({x}, {y}) object {object_id} shown as {shown!r}")


def page_structure_checks(driver, report):
    """Ids are unique, every metrics heading says which way is better, and interior coverage
    pixels are a red alarm only where both images trace the same geometry (report.json's numbers)."""
    ids = driver.execute_script("return [...document.querySelectorAll('[id]')].map(e => e.id)")
    dups = sorted({i for i in ids if ids.count(i) > 1})
    check(not dups, f"diff: every id is unique (duplicates: {dups})")
    check(driver.execute_script("return document.getElementById('inspector').tagName") == "H2",
          "diff: the contents link #inspector goes to the inspector's heading")
    heads = driver.execute_script(
        "return [...document.querySelectorAll('#metrics + .scroll table tr:first-child th')].map(t => t.textContent)")
    undirected = [t for t in heads[2:] if not any(m in t for m in ("\u2193", "\u2191", "\u21920", "(count)"))]
    check(len(heads) == 14 and heads[:2] == ["test", "against"] and not undirected,
          f"diff: every metrics heading says which direction is better (without: {undirected}, {len(heads)} headings)")
    doc = json.loads((report / "report.json").read_text())
    analytic = any(g.startswith("analytic") for g in doc["reference_geometry"])
    want = {"note": [], "alarm": []}
    for c in doc["comparisons"]:
        if c["coverage_interior"]:
            test, against = c["files"]["heatmap"][: -len("-flip.png")].split("-vs-")
            want["note" if against == "reference" and analytic else "alarm"].append(f"{test} against {against}")
    shown = driver.execute_script(
        "const r = {note: [], alarm: []}; for (const p of document.querySelectorAll('p.interior'))"
        " r[p.classList.contains('alarm') ? 'alarm' : 'note'].push(p.textContent.split(':')[0]); return r")
    check(analytic and want["note"] and shown == want,
          f"diff: interior coverage of the mesh against the analytic reference is a note, of one geometry an alarm "
          f"(shown {shown}, from report.json {want})")
    # Per object (the default scene has a sphere and a plane): a row per test against the reference and
    # object, whose masks split the whole comparison's (their pixels add up to at most its count).
    rows = driver.execute_script(
        "return [...document.querySelectorAll('#objects + p + .scroll tr')].slice(1)"
        ".map(r => [...r.cells].map(c => c.textContent))")
    whole = {c["files"]["heatmap"][: -len("-flip.png")].split("-vs-")[0]: c["pixels"]
             for c in doc["comparisons"] if c["files"]["heatmap"].endswith("-vs-reference-flip.png")}
    per = {}
    for r in rows:
        per.setdefault(r[0], []).append(int(r[-1]))
    check(set(per) == set(whole) and all(len(v) == 2 and 0 < sum(v) <= whole[t] for t, v in per.items()),
          f"diff: per-object rows for every test against the reference, two objects each, pixels within the whole "
          f"mask ({per} of {whole})")
    cells = driver.execute_script(
        "return [...document.querySelectorAll('#metrics + .scroll td:nth-child(13)')].map(t => t.className)")
    check(cells.count("alarm") == len(want["alarm"]) and cells.count("note") == len(want["note"]),
          f"diff: the interior cells are red only where the geometry is the same ({cells})")


def no_sideways_scroll_checks(driver):
    """At a 1200 px window the page does not scroll sideways (the metrics table scrolls in its box)."""
    driver.set_window_size(1200, 900)
    time.sleep(0.2)
    widths = driver.execute_script("return [document.documentElement.scrollWidth, document.documentElement.clientWidth]")
    check(widths[0] <= widths[1], f"diff: no sideways scrolling at a 1200 px window (scroll {widths[0]}, client {widths[1]})")
    driver.set_window_size(1400, 1000)


def diff_report_checks(driver, report, shots):
    open_report(driver, report / "report.html", shots, "diff")
    page_structure_checks(driver, report)
    ref = shadediff.read_image(str(report / "reference.exr"))
    test = shadediff.read_image(str(report / "raster-gouraud.exr"))
    height, width = ref["color"].shape[:2]
    canvas = driver.find_element(By.ID, "sd-cv-a")
    driver.execute_script("document.getElementById('inspector').scrollIntoView()")
    check(driver.execute_script("return [SD.state.a.id, SD.state.b.id]") == ["reference", "raster-gouraud"],
          "diff: the inspector opens on reference against raster-gouraud")
    # The default scene's colour is ambient + diffuse + specular + emission: the data leaves it out and
    # the page sums it (the hover checks below compare that sum with the EXR's stored colour).
    check(driver.execute_script("return Array.isArray(SD.state.a.background)")
          and b"color.R" not in (report / "reference.data.js").read_bytes(),
          "diff: the reference's colour is derived from its layers, not stored")
    # Pixels to probe: the brightest specular pixel, a background corner, and a few others.
    spec = ref["specular"].sum(axis=2)
    sy, sx = np.unravel_index(np.argmax(spec), spec.shape)
    probes = [(int(sx), int(sy)), (0, 0), (width // 3, 2 * height // 3)]
    check_hover_values(driver, canvas, "diff", ref, test, "raster-gouraud", probes, difference=True)

    # What is drawn: image pixel (x, y) of A, at its screen position, is reference.png's pixel.
    ref_png = np.asarray(Image.open(report / "reference.png").convert("RGB")).astype(int)
    gou_png = np.asarray(Image.open(report / "raster-gouraud.png").convert("RGB")).astype(int)
    differing = np.argwhere(np.abs(ref_png - gou_png).sum(axis=2) > 30)
    check(len(differing) > 0, "diff: reference and raster-gouraud differ somewhere (a pixel to watch)")
    py, px = (int(v) for v in differing[len(differing) // 2])

    def drawn(shot, x, y):
        cx, cy = screen_of(driver, x, y)
        return shot[int(cy), int(cx)]

    def matches(shot, png, x, y):
        return int(np.abs(drawn(shot, x, y) - png[y, x]).max()) <= 2

    a = canvas_shot(driver, canvas, shots, "diff-flicker-a")
    check(matches(a, ref_png, px, py), f"diff: flicker shows A = reference at ({px}, {py})")
    ActionChains(driver).send_keys("f").perform()
    b = canvas_shot(driver, canvas, shots, "diff-flicker-b")
    check(matches(b, gou_png, px, py) and not matches(b, ref_png, px, py),
          f"diff: key f flickers to B = raster-gouraud at ({px}, {py})")
    driver.find_element(By.ID, "sd-flip").click()
    c = canvas_shot(driver, canvas, shots, "diff-flicker-back")
    check(matches(c, ref_png, px, py), "diff: the A/B button flickers back to the reference")
    driver.find_element(By.ID, "sd-timed").click()
    seen = set()
    for _ in range(12):
        seen.add(driver.execute_script("return SD.state.shown"))
        time.sleep(0.1)
    driver.find_element(By.ID, "sd-timed").click()
    check(seen == {"a", "b"}, f"diff: timed flicker alternates ({seen})")

    # Swipe: left of the line A, right of it B.
    driver.find_element(By.CSS_SELECTOR, "[data-mode=swipe]").click()
    label = driver.find_element(By.ID, "sd-swipe-label")
    check(label.is_displayed() and "swipe" in label.text
          and driver.find_element(By.ID, "sd-swipe").get_attribute("aria-label"),
          f"diff: the swipe slider has a visible label ({label.text!r}) and an aria-label")
    for pos, want in ((990, ref_png), (10, gou_png)):
        driver.execute_script("const s = document.getElementById('sd-swipe'); s.value = arguments[0];"
                              "s.dispatchEvent(new Event('input'));", pos)
        shot = canvas_shot(driver, canvas, shots, f"diff-swipe-{pos}")
        check(matches(shot, want, px, py), f"diff: swipe at {pos / 10}% shows {'A' if pos > 500 else 'B'} at ({px}, {py})")

    # Zoom: after three zoom-ins about the centre, one image pixel covers a block of equal screen pixels.
    driver.find_element(By.CSS_SELECTOR, "[data-mode=flicker]").click()
    before = canvas_shot(driver, canvas, shots, "diff-zoom-fit")
    for _ in range(3):
        driver.find_element(By.ID, "sd-zoom-in").click()
    s = driver.execute_script("return SD.state.s")
    zoomed = canvas_shot(driver, canvas, shots, "diff-zoom-8x")
    check(abs(s - 8 * before.shape[1] / width) < 1e-6, f"diff: three zoom-ins give 8x ({s} screen px per pixel)")
    check(np.abs(zoomed - before).max() > 30, "diff: zoom changes what is shown")
    x0, y0 = width // 2, height // 2
    cx, cy = screen_of(driver, x0, y0)
    block = zoomed[int(cy - s / 2) + 1:int(cy + s / 2) - 1, int(cx - s / 2) + 1:int(cx + s / 2) - 1]
    check(block.size > 0 and np.abs(block - block[0, 0]).max() == 0 and int(np.abs(block[0, 0] - ref_png[y0, x0]).max()) <= 2,
          f"diff: zoomed pixel ({x0}, {y0}) is one flat {block.shape[:2]} block of its colour (nearest neighbour)")
    check(hover(driver, canvas, x0, y0) and close([float(v) for v in readout(driver)["ro-a-color"].split()],
                                                  [float(v) for v in ref["color"][y0, x0, :3]]),
          "diff: hovering the zoomed pixel shows its values")

    # Side by side: both canvases show the same region, A left and B right.
    driver.find_element(By.CSS_SELECTOR, "[data-mode=side]").click()
    driver.find_element(By.ID, "sd-fit").click()
    left = canvas_shot(driver, canvas, shots, "diff-side-a")
    right = canvas_shot(driver, driver.find_element(By.ID, "sd-cv-b"), shots, "diff-side-b")
    check(matches(left, ref_png, px, py) and matches(right, gou_png, px, py),
          f"diff: side by side shows A left and B right at ({px}, {py})")
    for _ in range(2):
        driver.find_element(By.ID, "sd-zoom-in").click()
    left = canvas_shot(driver, canvas, shots, "diff-side-a-zoom")
    right = canvas_shot(driver, driver.find_element(By.ID, "sd-cv-b"), shots, "diff-side-b-zoom")
    check(matches(left, ref_png, x0, y0) and matches(right, gou_png, x0, y0),
          "diff: zoom is synchronized in side by side")

    # Exposure: +2 EV multiplies the linear value by 4 before the sRGB encoding.
    driver.find_element(By.CSS_SELECTOR, "[data-mode=flicker]").click()
    driver.execute_script("const e = document.getElementById('sd-exposure'); e.value = 2;"
                          "e.dispatchEvent(new Event('input'));")
    bright = canvas_shot(driver, canvas, shots, "diff-exposure-plus2")
    mid = np.argwhere((ref["color"][..., :3].max(axis=2) > 0.05) & (ref["color"][..., :3].max(axis=2) < 0.2))
    check(len(mid) > 0, "diff: a pixel between 0.05 and 0.2 to expose")
    py, px = (int(v) for v in mid[len(mid) // 2])
    lin = [float(v) for v in ref["color"][py, px, :3]]
    want = [srgb8(4 * v) for v in lin]
    check(np.abs(drawn(bright, px, py) - np.array(want)).max() <= 2,
          f"diff: +2 EV draws pixel ({px}, {py}) as {want} ({drawn(bright, px, py)})")

    # A map: picking B = a FLIP map shows its values.
    driver.execute_script("SD.choose(null, 'raster-gouraud-vs-reference:flip')")
    check(hover(driver, canvas, px, py) and readout(driver).get("ro-b-flip", "") != "", "diff: a map's value shows on hover")
    # The signed and lost-energy maps the page computes from the two renders' layers: their values
    # are those of the EXRs (test - reference luminance; reference - test specular luminance, >= 0).
    lum = lambda v: 0.2126 * float(v[0]) + 0.7152 * float(v[1]) + 0.0722 * float(v[2])
    driver.execute_script("SD.choose(null, 'raster-gouraud-vs-reference:signed')")
    want = lum(test["color"][py, px]) - lum(ref["color"][py, px])
    shown = readout(driver).get("ro-b-signed", "") if hover(driver, canvas, px, py) else ""
    check(shown != "" and close([float(shown)], [want]), f"diff: ({px}, {py}) signed map shows {shown} = EXR {want}")
    driver.execute_script("SD.state.shown = 'b'; return SD.choose(null, 'raster-gouraud-vs-reference:specular_lost')")
    sx, sy = probes[0]
    want = max(lum(ref["specular"][sy, sx]) - lum(test["specular"][sy, sx]), 0.0)
    shown = readout(driver).get("ro-b-specular_lost", "") if hover(driver, canvas, sx, sy) else ""
    check(shown != "" and want > 0 and close([float(shown)], [want]),
          f"diff: ({sx}, {sy}) specular-lost map shows {shown} = EXR {want}")
    shot = canvas_shot(driver, canvas, shots, "diff-map-specular-lost")
    check(int(drawn(shot, sx, sy).sum()) > int(drawn(shot, 0, 0).sum()) + 30,
          f"diff: the lost-energy map is brighter at the highlight ({sx}, {sy}) than in the background")
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    check(not errors, "diff: no console errors after the interactions " + repr(errors[:3]))
    no_sideways_scroll_checks(driver)


def drawn_matches(driver, shot, png, x, y):
    """The canvas shot shows image pixel (x, y) as the PNG's pixel (to 2 of 255)."""
    cx, cy = screen_of(driver, x, y)
    return int(np.abs(shot[int(cy), int(cx)] - png[y, x]).max()) <= 2


def bench_report_checks(driver, report, shards, diff, shots):
    """The bench report (merged from two shards): shared theme, contents, plots, every job's renders
    as thumbnails, and the inspector on them, checked against `diff`'s EXRs of the coarse job's scene."""
    open_report(driver, report / "report.html", shots, "bench")
    svgs = driver.execute_script("return document.querySelectorAll('svg').length")
    check(svgs >= 2, f"bench: {svgs} plots drawn")
    background = driver.execute_script("return getComputedStyle(document.body).backgroundColor")
    diff_background = "rgb(22, 24, 28)"  # the theme's --bg, as in the diff report
    check(background == diff_background, f"bench: the diff report's theme ({background})")
    rows = json.loads((report / "results.json").read_text())["rows"]
    jobs = sorted({r["job"]: r["triangles"] for r in rows}.items(), key=lambda j: j[1])
    renders = ["reference", "ray-phong", "raster-flat", "raster-gouraud", "raster-phong"]
    figures = driver.execute_script("return [...document.querySelectorAll('figure[data-inspect]')].map(f => f.dataset.inspect)")
    want = [f"{j}/{r}" for j, _ in jobs for r in renders]
    check(sorted(figures) == sorted(want), f"bench: a thumbnail of every render of every job ({len(figures)} of {len(want)})")
    # The merged folder holds each job's images as its shard stored them.
    differ = [f"{j}/{f.name}" for j, _ in jobs for f in (report / "images" / j).iterdir()
              if not any((s / "images" / j / f.name).exists() and filecmp.cmp(f, s / "images" / j / f.name, shallow=False)
                         for s in shards)]
    check(not differ and all((report / "images" / j / "images.json").exists() for j, _ in jobs),
          f"bench: the merged images are the shards' (differing: {differ[:3]})")
    dangling = driver.execute_script(
        "const a = [...document.querySelectorAll('svg a')].map(a => a.getAttribute('href'));"
        "return [a.length, a.filter(h => !document.getElementById(h.slice(1)))]")
    check(dangling[0] >= 2 * len(jobs) and not dangling[1],
          f"bench: {dangling[0]} plot points link to their job's thumbnails (dangling: {dangling[1][:3]})")

    # The coarse job (8 x 4 segments): its Gouraud thumbnail opens in the inspector against its reference.
    job = jobs[0][0]
    thumb = driver.find_element(By.CSS_SELECTOR, f"figure[data-inspect='{job}/raster-gouraud'] img")
    driver.execute_script("arguments[0].scrollIntoView()", thumb)
    thumb.click()
    deadline = time.time() + 5
    while time.time() < deadline and driver.execute_script("return [SD.state.a.id, SD.state.b.id]") != [
            f"{job}/reference", f"{job}/raster-gouraud"]:
        time.sleep(0.05)
    check(driver.execute_script("return [SD.state.a.id, SD.state.b.id]") == [f"{job}/reference", f"{job}/raster-gouraud"],
          "bench: clicking a thumbnail opens it as B with its job's reference as A")
    ref = shadediff.read_image(str(diff / "reference.exr"))
    test = shadediff.read_image(str(diff / "raster-gouraud.exr"))
    height, width = ref["color"].shape[:2]
    canvas = driver.find_element(By.ID, "sd-cv-a")
    spec = ref["specular"].sum(axis=2)
    sy, sx = np.unravel_index(np.argmax(spec), spec.shape)
    check_hover_values(driver, canvas, "bench", ref, test, "raster-gouraud",
                       ((int(sx), int(sy)), (0, 0), (width // 3, height // 2)), object_name="sphere")

    # Flicker and swipe show the job's PNGs, at a pixel where they differ.
    ref_png = np.asarray(Image.open(report / "images" / job / "reference.png").convert("RGB")).astype(int)
    gou_png = np.asarray(Image.open(report / "images" / job / "raster-gouraud.png").convert("RGB")).astype(int)
    differing = np.argwhere(np.abs(ref_png - gou_png).sum(axis=2) > 30)
    check(len(differing) > 0, "bench: the coarse job's reference and Gouraud differ somewhere")
    py, px = (int(v) for v in differing[len(differing) // 2])
    driver.execute_script("document.getElementById('inspector').scrollIntoView()")
    a = canvas_shot(driver, canvas, shots, "bench-flicker-a")
    ActionChains(driver).send_keys("f").perform()
    b = canvas_shot(driver, canvas, shots, "bench-flicker-b")
    check(drawn_matches(driver, a, ref_png, px, py) and drawn_matches(driver, b, gou_png, px, py)
          and not drawn_matches(driver, b, ref_png, px, py),
          f"bench: flicker shows the reference, then key f Gouraud, at ({px}, {py})")
    driver.find_element(By.CSS_SELECTOR, "[data-mode=swipe]").click()
    for pos, png in ((990, ref_png), (10, gou_png)):
        driver.execute_script("const s = document.getElementById('sd-swipe'); s.value = arguments[0];"
                              "s.dispatchEvent(new Event('input'));", pos)
        shot = canvas_shot(driver, canvas, shots, f"bench-swipe-{pos}")
        check(drawn_matches(driver, shot, png, px, py), f"bench: swipe at {pos / 10}% shows {'A' if pos > 500 else 'B'} at ({px}, {py})")
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    check(not errors, "bench: no console errors after the interactions " + repr(errors[:3]))


def main():
    exe, scenes, out = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    shots = out / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    report = out / "diff"
    bench, shards, bench_diff = out / "bench", [out / "bench-shard-1", out / "bench-shard-2"], out / "bench-diff"
    for folder in (report, bench, *shards, bench_diff):  # bench keeps stored jobs: start from nothing
        shutil.rmtree(folder, ignore_errors=True)
    subprocess.run([exe, "diff", str(scenes / "default.json"), "--width", "160", "--height", "120",
                    "--out", str(report)], check=True, stdout=subprocess.DEVNULL)
    # The two-job bench as two shards and their merge; `diff` of its coarse job's scene at its size
    # gives the values the bench's inspector must show.
    suite = pathlib.Path(__file__).parent / "tiny-bench.json"
    for k, shard in enumerate(shards, 1):
        subprocess.run([exe, "bench", str(suite), "--shard", f"{k}/2", "--out", str(shard)],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    subprocess.run([exe, "bench", "merge", *map(str, shards), "--out", str(bench)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sphere = pathlib.Path(__file__).resolve().parents[2] / "bench" / "scenes" / "sphere.json"
    scene = json.loads("\n".join(l for l in sphere.read_text().splitlines() if not l.lstrip().startswith("//")))
    scene["objects"][0]["segments"], scene["objects"][0]["rings"] = 8, 4  # tiny-bench.json's first value
    bench_diff.mkdir(parents=True)
    (bench_diff / "sphere-8x4.json").write_text(json.dumps(scene))
    subprocess.run([exe, "diff", str(bench_diff / "sphere-8x4.json"), "--width", "64", "--height", "48",
                    "--out", str(bench_diff / "out")], check=True, stdout=subprocess.DEVNULL)
    driver = browser()
    try:
        diff_report_checks(driver, report, shots)
        bench_report_checks(driver, bench, shards, bench_diff / "out", shots)
    finally:
        driver.quit()
    print(f"screenshots in {shots}")
    if failures:
        print(f"{len(failures)} checks failed", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
