"""LDR-FLIP (Andersson et al. 2020) written directly from the paper with 2-D (non-separable) filters
in numpy/scipy, as an independent check of shadediff's separable C++ implementation.
Inputs: HxWx3 linear RGB in [0, 1]. Returns the HxW error map."""
import numpy as np
from scipy import ndimage

_M = np.array([[10135552 / 24577794, 8788810 / 24577794, 4435075 / 24577794],
               [2613072 / 12288897, 8788810 / 12288897, 887015 / 12288897],
               [1425312 / 73733382, 8788810 / 73733382, 70074185 / 73733382]])
_MINV = np.linalg.inv(_M)
_WHITE = _M.sum(axis=1)


def _xyz(rgb):
    return rgb @ _M.T


def _ycxcz(rgb):
    n = _xyz(rgb) / _WHITE
    return np.stack([116 * n[..., 1] - 16, 500 * (n[..., 0] - n[..., 1]), 200 * (n[..., 1] - n[..., 2])], -1)


def _ycxcz_to_rgb(o):
    y = (o[..., 0] + 16) / 116
    xyz = np.stack([y + o[..., 1] / 500, y, y - o[..., 2] / 200], -1) * _WHITE
    return xyz @ _MINV.T


def lab_hunt(rgb):
    t = _xyz(rgb) / _WHITE
    d = 6 / 29
    f = np.where(t > d ** 3, np.cbrt(t), t / (3 * d * d) + 4 / 29)
    L = 116 * f[..., 1] - 16
    a = 500 * (f[..., 0] - f[..., 1])
    b = 200 * (f[..., 1] - f[..., 2])
    return np.stack([L, 0.01 * L * a, 0.01 * L * b], -1)


def hyab(x, y):
    d = x - y
    return np.abs(d[..., 0]) + np.hypot(d[..., 1], d[..., 2])


def _csf(ppd, a1, b1, a2, b2):
    r = int(np.ceil(3 * np.sqrt(0.04 / (2 * np.pi ** 2)) * ppd))
    x, y = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1))
    z = (x / ppd) ** 2 + (y / ppd) ** 2
    s = a1 * np.sqrt(np.pi / b1) * np.exp(-np.pi ** 2 * z / b1) + a2 * np.sqrt(np.pi / b2) * np.exp(-np.pi ** 2 * z / b2)
    return s / s.sum()


def _features(yn, ppd, kind):
    sd = 0.5 * 0.082 * ppd
    r = int(np.ceil(3 * sd))
    x, y = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1))
    g = np.exp(-(x ** 2 + y ** 2) / (2 * sd * sd))
    gx = -x * g if kind == 'edge' else (x ** 2 / (sd * sd) - 1) * g
    gx = np.where(gx < 0, gx / -gx[gx < 0].sum(), gx / gx[gx > 0].sum())
    fx = ndimage.correlate(yn, gx, mode='nearest')
    fy = ndimage.correlate(yn, gx.T, mode='nearest')
    return np.hypot(fx, fy)


def flip(ref, test, ppd=3840 * np.pi / 180):
    out = []
    for img in (ref, test):
        o = _ycxcz(img.astype(np.float64))
        k = [_csf(ppd, 1, 0.0047, 0, 1e-5), _csf(ppd, 1, 0.0053, 0, 1e-5), _csf(ppd, 34.1, 0.04, 13.5, 0.025)]
        f = np.stack([ndimage.correlate(o[..., c], k[c], mode='nearest') for c in range(3)], -1)
        rgb = np.clip(_ycxcz_to_rgb(f), 0, 1)
        yn = (o[..., 0] + 16) / 116
        out.append((lab_hunt(rgb), _features(yn, ppd, 'edge'), _features(yn, ppd, 'point')))
    (lr, er, pr), (lt, et, pt) = out
    qc, qf, pc, ptt = 0.7, 0.5, 0.4, 0.95
    cmax = hyab(lab_hunt(np.array([0.0, 1.0, 0.0])), lab_hunt(np.array([0.0, 0.0, 1.0]))) ** qc
    dc = hyab(lr, lt) ** qc
    dc = np.where(dc < pc * cmax, ptt / (pc * cmax) * dc, ptt + (dc - pc * cmax) / (cmax - pc * cmax) * (1 - ptt))
    df = (np.maximum(np.abs(er - et), np.abs(pr - pt)) / np.sqrt(2)) ** qf
    return dc ** (1 - df)
