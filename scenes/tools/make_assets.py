#!/usr/bin/python3
"""Generates the assets the scenes use, deterministically, with the standard library only:
textures/crate.png (a wooden crate face: frame, planks, a diagonal brace, nails) and
models/figure.obj + figure.mtl (a low-poly armoured figure standing on a crate, with texture
coordinates, quads, n-gon caps, normals on boxes and helmet but not on the limbs, and three
materials).
Run from anywhere: /usr/bin/python3 scenes/tools/make_assets.py"""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.dirname(HERE)


def write_png(path, w, h, pixel):
    rows = []
    for y in range(h):
        row = bytearray([0])  # filter type 0 per row
        for x in range(w):
            row += bytes(pixel(x, y))
        rows.append(bytes(row))

    def chunk(tag, data):
        return struct.pack('>I', len(data)) + tag + data + struct.pack('>I', zlib.crc32(tag + data) & 0xffffffff)

    png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
    png += chunk(b'IDAT', zlib.compress(b''.join(rows), 9)) + chunk(b'IEND', b'')
    with open(path, 'wb') as f:
        f.write(png)


def crate(x, y, n=256):
    """sRGB bytes of a crate face: a frame 24 texels wide, planks, a brace from bottom-left to
    top-right, and nails at the frame corners."""
    frame = 24
    light, dark = (176, 124, 72), (122, 80, 42)
    u, v = x / n, y / n
    in_frame = x < frame or y < frame or x >= n - frame or y >= n - frame
    # The brace: within 14 texels of the anti-diagonal (image y grows downwards).
    on_brace = abs((x + y) - (n - 1)) < 20 and not in_frame
    if in_frame or on_brace:
        base = light
        grain = 0.5 + 0.5 * math.sin((u + v if on_brace else (v if x < frame or x >= n - frame else u)) * 90.0)
    else:
        plank = (y - frame) // ((n - 2 * frame) // 4)  # four horizontal planks
        base = dark if plank % 2 else (150, 102, 58)
        grain = 0.5 + 0.5 * math.sin(u * 70.0 + 3.0 * math.sin(v * 9.0 + plank))
        if (y - frame) % ((n - 2 * frame) // 4) < 2:
            base, grain = (60, 38, 20), 0.0  # the gap between planks
    k = 0.85 + 0.15 * grain
    col = [min(255, int(c * k)) for c in base]
    for cx in (frame // 2, n - 1 - frame // 2):
        for cy in (frame // 2, n - 1 - frame // 2):
            if (x - cx) ** 2 + (y - cy) ** 2 < 16:
                col = [70, 70, 76]  # nail heads
    return col


class Obj:
    def __init__(self):
        self.v, self.vt, self.vn, self.lines = [], [], [], []

    def vert(self, p):
        self.v.append(p)
        return len(self.v)

    def tex(self, t):
        self.vt.append(t)
        return len(self.vt)

    def box(self, lo, hi, material):
        """An axis-aligned box as six quads (counter-clockwise from outside), uvs and a flat vn
        per face."""
        self.lines.append('usemtl ' + material)
        x0, y0, z0 = lo
        x1, y1, z1 = hi
        faces = [  # corners counter-clockwise seen from outside, starting at uv (0, 0)
            [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)],  # +z
            [(x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0)],  # -z
            [(x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1)],  # +x
            [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)],  # -x
            [(x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0)],  # +y
            [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)],  # -y
        ]
        normals = [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0)]
        uvs = [self.tex(t) for t in [(0, 0), (1, 0), (1, 1), (0, 1)]]
        for f, n in zip(faces, normals):
            ids = [self.vert(p) for p in f]
            self.vn.append(n)
            self.lines.append('f ' + ' '.join('%d/%d/%d' % (i, t, len(self.vn)) for i, t in zip(ids, uvs)))

    def limb(self, centre, radius, y0, y1, sides, material):
        """A vertical prism with n-gon caps (one polygon each), uvs around, no vn."""
        self.lines.append('usemtl ' + material)
        cx, cz = centre
        bottom, top, tb, tt = [], [], [], []
        for j in range(sides + 1):
            a = 2 * math.pi * j / sides
            p = (cx + radius * math.cos(a), cz - radius * math.sin(a))
            if j < sides:
                bottom.append(self.vert((p[0], y0, p[1])))
                top.append(self.vert((p[0], y1, p[1])))
            tb.append(self.tex((j / sides, 0)))
            tt.append(self.tex((j / sides, 1)))
        for j in range(sides):
            k = (j + 1) % sides
            self.lines.append('f %d/%d %d/%d %d/%d %d/%d' % (bottom[j], tb[j], bottom[k], tb[j + 1],
                                                            top[k], tt[j + 1], top[j], tt[j]))
        c = self.tex((0.5, 0.5))
        self.lines.append('f ' + ' '.join('%d/%d' % (i, c) for i in top))              # from +y
        self.lines.append('f ' + ' '.join('%d/%d' % (i, c) for i in reversed(bottom)))  # from -y

    def helmet(self, centre, radius, segments, rings, material):
        """A UV sphere with vn (the analytic normals), quads between rings, triangles at the
        poles, written with negative (relative) indices for the normals."""
        self.lines.append('usemtl ' + material)
        cx, cy, cz = centre
        grid = []
        for i in range(rings + 1):
            th = math.pi * i / rings
            row = []
            for j in range(segments + 1):
                ph = 2 * math.pi * j / segments
                d = (math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph))
                vi = self.vert((cx + radius * d[0], cy + radius * d[1], cz + radius * d[2]))
                ti = self.tex((j / segments, 1 - i / rings))
                self.vn.append(d)
                row.append((vi, ti, len(self.vn)))
            grid.append(row)
        for i in range(rings):
            for j in range(segments):
                a, b, c, d = grid[i][j], grid[i + 1][j], grid[i + 1][j + 1], grid[i][j + 1]
                # The fans at the poles: the pole corner is a at the top and b at the bottom.
                corners = [a, b, c] if i == 0 else ([a, b, d] if i == rings - 1 else [a, b, c, d])
                n = len(self.vn)
                self.lines.append('f ' + ' '.join('%d/%d/%d' % (v, t, nn - n - 1) for v, t, nn in corners))


def figure():
    o = Obj()
    o.box((-0.6, 0.0, -0.6), (0.6, 1.2, 0.6), 'crate')                # the crate it stands on
    o.limb((-0.18, 0.0), 0.13, 1.2, 2.0, 8, 'armour')                  # legs
    o.limb((0.18, 0.0), 0.13, 1.2, 2.0, 8, 'armour')
    o.box((-0.1, 1.95, -0.05), (0.1, 2.1, 0.05), 'undersuit')          # hips
    o.box((-0.34, 2.0, -0.2), (0.34, 2.75, 0.2), 'armour')             # torso
    o.limb((-0.45, 0.0), 0.1, 2.05, 2.72, 8, 'armour')                 # arms
    o.limb((0.45, 0.0), 0.1, 2.05, 2.72, 8, 'armour')
    o.box((-0.08, 2.75, -0.08), (0.08, 2.85, 0.08), 'undersuit')       # neck
    o.box((-0.16, 3.0, 0.17), (0.16, 3.1, 0.25), 'undersuit')          # visor
    # Last: its relative vn indices count back from the file's final number of normals.
    o.helmet((0.0, 3.05, 0.0), 0.24, 16, 8, 'armour')
    lines = ['# A low-poly armoured figure on a crate, made by scenes/tools/make_assets.py.',
             '# Quads, n-gon caps and triangles; vt everywhere; flat vn on the boxes, smooth vn (negative',
             '# indices) on the helmet, none on the limbs (the loader computes smooth normals there).',
             'mtllib figure.mtl', 'o figure']
    lines += ['v %.6f %.6f %.6f' % p for p in o.v]
    lines += ['vt %.6f %.6f' % t for t in o.vt]
    lines += ['vn %.6f %.6f %.6f' % n for n in o.vn]
    lines += o.lines
    with open(os.path.join(SCENES, 'models', 'figure.obj'), 'w') as f:
        f.write('\n'.join(lines) + '\n')
    mtl = ['# Materials of figure.obj.',
           'newmtl armour', 'Ka 0.9 0.9 0.92', 'Kd 0.9 0.9 0.92', 'Ks 0.8 0.8 0.8', 'Ns 96', '',
           'newmtl undersuit', 'Ka 0.05 0.05 0.06', 'Kd 0.05 0.05 0.06', 'Ks 0.3 0.3 0.3', 'Ns 16', '',
           'newmtl crate', 'Kd 1 1 1', 'Ks 0.1 0.1 0.1', 'Ns 8', 'map_Kd ../textures/crate.png']
    with open(os.path.join(SCENES, 'models', 'figure.mtl'), 'w') as f:
        f.write('\n'.join(mtl) + '\n')


if __name__ == '__main__':
    os.makedirs(os.path.join(SCENES, 'textures'), exist_ok=True)
    os.makedirs(os.path.join(SCENES, 'models'), exist_ok=True)
    write_png(os.path.join(SCENES, 'textures', 'crate.png'), 256, 256, crate)
    figure()
