"""shadediff compare against independent computations:
- ssim against scikit-image's structural_similarity(a, b, data_range=1, gaussian_weights=True,
  sigma=1.5, use_sample_covariance=False, channel_axis=2), within 1e-4, on >= 5 pairs including a
  real render pair (shadediff ray: exact against gouraud, as 8-bit PNG);
- mae, rmse, psnr against numpy, within 1e-6 relative;
- flip: identical images give 0; flat greys give the paper's redistributed HyAB distance; and a
  textured pair agrees with flip_numpy.py (2-D filters, written from the paper) within 1e-4.
Usage: /usr/bin/python3 validate_metrics.py --shadediff EXE --workdir DIR"""
import os
import shutil

import numpy as np
from skimage.metrics import structural_similarity

import common
import flip_numpy

SCENE = """{
  "image": { "width": 96, "height": 72, "background": [0.02, 0.02, 0.05] },
  "camera": { "eye": [0, 1.5, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fovy": 45, "near": 0.1, "far": 50 },
  "materials": { "shiny": { "diffuse": [0.6, 0.2, 0.2], "specular": [1, 1, 1], "shininess": 48 },
                 "floor": { "diffuse": [0.5, 0.5, 0.5], "specular": [0.5, 0.5, 0.5], "shininess": 16 } },
  "lights": [ { "type": "ambient", "color": [0.08, 0.08, 0.08] },
              { "type": "point", "position": [2, 3, 2], "diffuse": [1, 1, 1], "specular": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 1, "segments": 12, "rings": 6, "material": "shiny" },
               { "shape": "plane", "size": [6, 6], "subdivisions": [2, 2], "material": "floor",
                 "transform": { "translate": [0, -1, 0] } } ]
}
"""


def numpy_metrics(a, b):
    d = b.astype(np.float64) - a.astype(np.float64)
    mse = np.mean(d * d)
    return {'mae': np.mean(np.abs(d)), 'rmse': np.sqrt(mse), 'psnr': 10 * np.log10(1 / mse), 'max_abs': np.max(np.abs(d))}


def skimage_ssim(a, b):
    return structural_similarity(a.astype(np.float64), b.astype(np.float64), data_range=1, gaussian_weights=True,
                                 sigma=1.5, use_sample_covariance=False, channel_axis=2)


def main():
    args = common.required_options('shadediff', 'workdir')
    exe, wd = args.shadediff, args.workdir
    shutil.rmtree(wd, ignore_errors=True)
    os.makedirs(wd)
    rng = np.random.default_rng(20201)
    chk = common.Checker()

    pairs = []  # (name, ref path, test path, ref values, test values)
    def float_pair(name, a, b):
        pa, pb = os.path.join(wd, name + '_ref.tif'), os.path.join(wd, name + '_test.tif')
        common.write_float_tiff(pa, a)
        common.write_float_tiff(pb, b)
        pairs.append((name, pa, pb, a.astype(np.float32), b.astype(np.float32)))

    h, w = 72, 96
    yy, xx = np.mgrid[0:h, 0:w]
    smooth = (0.5 + 0.4 * np.sin(xx[..., None] / 9.0 + np.arange(3)) * np.cos(yy[..., None] / 6.0)).astype(np.float32)
    float_pair('noise', rng.random((h, w, 3)), rng.random((h, w, 3)))
    float_pair('smooth_plus_noise', smooth, np.clip(smooth + 0.04 * rng.standard_normal(smooth.shape), 0, 1))
    float_pair('odd_size', rng.random((23, 37, 3)), np.clip(rng.random((23, 37, 3)) * 0.5 + 0.25, 0, 1))
    blurred = smooth.copy()
    blurred[1:-1, 1:-1] = (smooth[:-2, 1:-1] + smooth[2:, 1:-1] + smooth[1:-1, :-2] + smooth[1:-1, 2:]) / 4
    float_pair('blurred', smooth, blurred)
    # 8-bit PNG pair: metrics on the stored values / 255
    pa, pb = os.path.join(wd, 'png_ref.png'), os.path.join(wd, 'png_test.png')
    va = common.write_png8(pa, smooth)
    vb = common.write_png8(pb, np.clip(smooth * 0.9 + 0.05, 0, 1))
    pairs.append(('png8', pa, pb, va, vb))
    # A real render pair: the ray caster's exact and gouraud images of the same scene.
    scene = os.path.join(wd, 'scene.json')
    with open(scene, 'w') as f:
        f.write(SCENE)
    # EXR renders (every AOV); python reads their RGB through oiiotool's float TIFF copy.
    ra, rb = os.path.join(wd, 'render_exact.exr'), os.path.join(wd, 'render_gouraud.exr')
    common.run([exe, 'ray', scene, '-o', ra, '--shading', 'exact'])
    common.run([exe, 'ray', scene, '-o', rb, '--shading', 'gouraud'])
    pairs.append(('render_exact_vs_gouraud', ra, rb, common.exr_rgb(ra), common.exr_rgb(rb)))

    for name, pa, pb, a, b in pairs:
        j, _ = common.compare_json(exe, pa, pb, wd)
        m = j['metrics']
        chk.close(name + ': ssim vs skimage', m['ssim'], skimage_ssim(a, b), 1e-4)
        ref = numpy_metrics(a, b)
        for key in ('mae', 'rmse', 'psnr'):
            chk.close(name + ': ' + key + ' vs numpy', m[key], ref[key], 1e-6, relative=True)
        chk.close(name + ': max_abs vs numpy', m['max_abs'], ref['max_abs'], 1e-6, relative=True)

    # flip: identical images give exactly 0
    j, _ = common.compare_json(exe, pairs[1][1], pairs[1][1], wd)
    chk.close('flip of identical images', j['metrics']['flip'], 0.0, 0.0)
    chk.true('identical images: psnr null and identical true', j['metrics']['psnr'] is None and j['identical'])

    # flip known answer: flat greys. The CSF filters keep a constant, the feature detectors give 0,
    # so every pixel's error is the redistributed HyAB distance of the two greys' Hunt-adjusted L*a*b*.
    for g1, g2 in ((0.2, 0.3), (0.05, 0.6), (0.0, 1.0)):
        a = np.full((40, 48, 3), g1, np.float32)
        b = np.full((40, 48, 3), g2, np.float32)
        pa, pb = os.path.join(wd, 'grey_a.tif'), os.path.join(wd, 'grey_b.tif')
        common.write_float_tiff(pa, a)
        common.write_float_tiff(pb, b)
        j, _ = common.compare_json(exe, pa, pb, wd, ['--metric', 'flip'])
        cmax = flip_numpy.hyab(flip_numpy.lab_hunt(np.array([0.0, 1.0, 0.0])), flip_numpy.lab_hunt(np.array([0.0, 0.0, 1.0]))) ** 0.7
        dc = flip_numpy.hyab(flip_numpy.lab_hunt(np.array([g1] * 3)), flip_numpy.lab_hunt(np.array([g2] * 3))) ** 0.7
        pc = 0.4 * cmax
        want = 0.95 / pc * dc if dc < pc else 0.95 + (dc - pc) / (cmax - pc) * 0.05
        chk.close('flip of flat greys %.2f vs %.2f' % (g1, g2), j['metrics']['flip'], float(want), 1e-4)

    # flip against the 2-D numpy implementation on textured pairs
    for idx in (1, 3, 5):
        name, pa, pb, a, b = pairs[idx]
        j, _ = common.compare_json(exe, pa, pb, wd, ['--metric', 'flip'])
        lin = lambda v: np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4) if name.startswith('png') else np.clip(v, 0, 1)
        chk.close(name + ': flip vs flip_numpy (2-D filters)', j['metrics']['flip'],
                  float(flip_numpy.flip(lin(a), lin(b)).mean()), 1e-4)
    chk.finish()


if __name__ == '__main__':
    main()
