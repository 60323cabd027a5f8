"""Shared helpers of the validation scripts: their options, run shadediff, write images python and OpenImageIO
both read."""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
import tifffile
from PIL import Image


def required_options(*names):
    """The script's command line: each of `names` an option --NAME that must be given (a path)."""
    ap = argparse.ArgumentParser()
    for name in names:
        ap.add_argument('--' + name, required=True)
    return ap.parse_args()


def run(args, check=True):
    p = subprocess.run(args, capture_output=True, text=True)
    if check and p.returncode not in (0, 1):
        sys.exit("command failed (%d): %s\n%s%s" % (p.returncode, " ".join(args), p.stdout, p.stderr))
    return p


def write_float_tiff(path, img):
    """HxWx3 float32, stored exactly (shadediff reads it as linear float)."""
    tifffile.imwrite(path, np.ascontiguousarray(img.astype(np.float32)), photometric='rgb')


def write_png8(path, img):
    """HxWx3 in [0, 1], quantized to 8 bits as stored values; returns the stored values / 255."""
    q = np.clip(np.round(img * 255), 0, 255).astype(np.uint8)
    Image.fromarray(q, 'RGB').save(path)
    return q.astype(np.float64) / 255.0


def read_png8(path):
    return np.asarray(Image.open(path).convert('RGB')).astype(np.float64) / 255.0


def exr_rgb(path):
    """The R, G, B channels of an EXR as float32, through oiiotool (openimageio-tools)."""
    tif = path + '.rgb.tif'
    run(['oiiotool', path, '--ch', 'R,G,B', '-d', 'float', '--compression', 'none', '-o', tif])
    return tifffile.imread(tif).astype(np.float32)


def compare_json(exe, ref, test, workdir, extra=()):
    out = os.path.join(workdir, 'cmp.json')
    p = run([exe, 'compare', ref, test, '--json', out, *extra])
    with open(out) as f:
        return json.load(f), p


class Checker:
    def __init__(self):
        self.failures = 0
        self.checks = 0

    def close(self, name, got, want, tol, relative=False):
        self.checks += 1
        err = abs(got - want) / (abs(want) if relative and want != 0 else 1.0)
        ok = err <= tol
        print("%-4s %-48s shadediff %.10g  expected %.10g  (%s err %.3g, tol %g)"
              % ("ok" if ok else "FAIL", name, got, want, "rel" if relative else "abs", err, tol))
        if not ok:
            self.failures += 1

    def true(self, name, cond, detail=""):
        self.checks += 1
        print("%-4s %s %s" % ("ok" if cond else "FAIL", name, detail))
        if not cond:
            self.failures += 1

    def finish(self):
        print("%d checks, %d failures" % (self.checks, self.failures))
        sys.exit(1 if self.failures else 0)
