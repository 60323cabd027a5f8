#!/usr/bin/python3
"""Load-to-interactive of a diff or bench report in headless Chromium, and its folder's size against its PNGs.

  /usr/bin/python3 bench/report_load.py REPORT_DIR [ROUNDS]

Each round opens REPORT_DIR/report.html from file:// in a new tab of one headless Chromium and
reads the time from navigation start until the inspector has decoded and drawn its first two
images (the page sets body[data-ready-ms]), and until the data behind the first hover (every layer
of both images) is inflated (body[data-hover-ms]). Prints every round, the medians, and the sizes.
A benchmark, not a test: it asserts nothing about time."""
import math
import pathlib
import statistics
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service


def main():
    folder = pathlib.Path(sys.argv[1]).resolve()
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    times, hovers = [], []
    try:
        for _ in range(rounds):
            driver.get("about:blank")
            driver.get((folder / "report.html").as_uri())
            deadline = time.time() + 60
            ready = None
            while time.time() < deadline and ready is None:
                ready = driver.execute_script("return document.body && document.body.dataset.readyMs || null")
                time.sleep(0.02)
            if ready is None:
                sys.exit("report_load: the inspector did not become ready within 60 s")
            times.append(float(ready) / 1000)
            hover = None
            marks = driver.execute_script("return SD.init.toString().includes('hoverMs')")  # older reports: nan
            while marks and time.time() < deadline and hover is None:
                hover = driver.execute_script("return document.body.dataset.hoverMs || null")
                time.sleep(0.02)
            hovers.append(float(hover) / 1000 if hover else math.nan)
            print(f"load to interactive: {times[-1]:.3f} s, hover values of both images ready: {hovers[-1]:.3f} s", flush=True)
    finally:
        driver.quit()
    # Every file under the folder (a bench report's pictures are in images/<job>/).
    size = lambda pattern: sum(f.stat().st_size for f in folder.rglob(pattern) if f.is_file())
    png, exr, total = size("*.png"), size("*.exr"), size("*")
    print(f"median {statistics.median(times):.3f} s over {rounds} rounds (min {min(times):.3f}, max {max(times):.3f}); "
          f"hover values ready: median {statistics.median(hovers):.3f} s")
    print(f"PNG {png / 1e6:.2f} MB, data scripts {size('*data.js') / 1e6:.2f} MB, EXR {exr / 1e6:.2f} MB, "
          f"all {total / 1e6:.2f} MB: folder / PNG {total / png:.2f}, without the EXRs {(total - exr) / png:.2f}")


if __name__ == "__main__":
    main()
