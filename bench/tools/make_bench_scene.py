#!/usr/bin/env python3
"""Writes the ray caster's benchmark scene into a folder (never committed: ~80 MB of text).

  sphere_1m.obj     a UV sphere of radius 1 with 1000 segments and 501 rings: exactly
                    2 * 1000 * 500 = 1,000,000 triangles (pole caps are fans) over 500,002
                    vertices, with vertex normals (v//vn faces, no uvs); the same triangle count
                    as core's `sphere` shape with the same segments and rings
  bench_scene.json  1920x1080, the sphere's disc covering ~37% of the frame, four light types
                    (ambient, point, spot, distant), `normals: file`
  camera.txt        the same camera and size as Embree viewer options (--vp --vi --vu --fov
                    --size), to pass as `viewer -c camera.txt`; the viewer's --fov is vertical,
                    like the scene's fovy

Used by bench/rt_whole_process.sh and, through SHADEDIFF_BENCH_SCENE, by rt_primary_bench.
Usage: make_bench_scene.py OUT_DIR [SEGMENTS RINGS]
"""
import json
import math
import os
import sys


def main():
    out = sys.argv[1]
    segments = int(sys.argv[2]) if len(sys.argv) > 2 else 1000
    rings = int(sys.argv[3]) if len(sys.argv) > 3 else 501
    if segments < 3 or rings < 2:
        sys.exit("make_bench_scene.py: error: SEGMENTS must be >= 3 and RINGS >= 2")
    os.makedirs(out, exist_ok=True)
    obj = os.path.join(out, "sphere_1m.obj")
    lines = ["# UV sphere, %d segments, %d rings, %d triangles\n" % (segments, rings, 2 * segments * (rings - 1))]
    verts = [(0.0, 1.0, 0.0)]
    for i in range(1, rings):
        theta = math.pi * i / rings
        st, ct = math.sin(theta), math.cos(theta)
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            verts.append((math.cos(phi) * st, ct, -math.sin(phi) * st))
    verts.append((0.0, -1.0, 0.0))
    # Rounded first, and + 0.0 turns -0.0 into 0.0: no "-0.0000000" in the file.
    verts = [tuple(round(c, 7) + 0.0 for c in v) for v in verts]
    for x, y, z in verts:
        lines.append("v %.7f %.7f %.7f\n" % (x, y, z))
    for x, y, z in verts:
        lines.append("vn %.7f %.7f %.7f\n" % (x, y, z))

    def ring(i, j):  # 1-based OBJ index of ring i (1..rings-1), column j (wraps)
        return 2 + (i - 1) * segments + (j % segments)

    south = len(verts)
    for j in range(segments):  # counter-clockwise seen from outside
        a, b = ring(1, j), ring(1, j + 1)
        lines.append("f 1//1 %d//%d %d//%d\n" % (a, a, b, b))
    for i in range(1, rings - 1):
        for j in range(segments):
            a, b, c, d = ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1)
            lines.append("f %d//%d %d//%d %d//%d\n" % (a, a, b, b, c, c))
            lines.append("f %d//%d %d//%d %d//%d\n" % (a, a, c, c, d, d))
    for j in range(segments):
        a, b = ring(rings - 1, j), ring(rings - 1, j + 1)
        lines.append("f %d//%d %d//%d %d//%d\n" % (a, a, south, south, b, b))
    with open(obj, "w") as f:
        f.writelines(lines)

    # The scene is bench/tools/primary_scene.json (rt_primary_bench reads it too) with its procedural
    # sphere swapped for this OBJ. The disc's radius on screen is tan(asin(1 / 2.8)) / tan(22.5 deg)
    # = 0.92 of half the height: pi * (0.92 * 540)^2 / (1920 * 1080) = 37% of the pixels hit it.
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "primary_scene.json")) as f:
        scene = json.load(f)
    scene["objects"] = [{"shape": "mesh", "file": "sphere_1m.obj", "normals": "file", "material": "plastic"}]
    eye, fovy = scene["camera"]["eye"], scene["camera"]["fovy"]
    with open(os.path.join(out, "bench_scene.json"), "w") as f:
        json.dump(scene, f, indent=2)
        f.write("\n")
    with open(os.path.join(out, "camera.txt"), "w") as f:
        f.write("--vp %g %g %g --vi 0 0 0 --vu 0 1 0 --fov %g --size 1920 1080\n" % (eye[0], eye[1], eye[2], fovy))
    print("%s: %d triangles, %d vertices; %s; %s" % (obj, 2 * segments * (rings - 1), len(verts),
                                                    os.path.join(out, "bench_scene.json"),
                                                    os.path.join(out, "camera.txt")))


if __name__ == "__main__":
    main()
