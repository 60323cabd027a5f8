"""The lecture's textured quad, step by step in PyOpenGL, drawn headless and graded against
shadediff's reference for every wrap mode and both filters.

    PYTHONPATH=build/cli python3 examples/pyopengl/textured_quad.py [--wrong] [--scene FILE]

The quad of scenes/textured-quad.json, unlit (the lecture's FragColor = texture(...)): each case
writes that scene with one wrap mode and filter, texture coordinates from -0.5 to 1.5 so the wrap
shows, one ambient light of 1 and an ambient-only material, so the reference's colour is the texel
itself. --wrong swaps s and t in the vertex data (a classic mistake): every case must then fail.
Exit 0 when every case passes, 1 when one fails, 2 on bad input, 3 without a GL context."""
import argparse
import json
import os
import tempfile

import gl_headless  # first: it selects PyOpenGL's EGL platform
import numpy as np
from OpenGL import GL as gl
from PIL import Image as PILImage

import shadediff

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "scenes", "textured-quad.json")
WRAPS = ["repeat", "mirrored_repeat", "clamp_to_edge", "clamp_to_border"]
FILTERS = ["nearest", "linear"]
SIZE = 128  # pixels: small and quick
# The raster-vs-ray noise floor of a texture lookup (docs/external.md): the interpolated uv differs
# by ~1e-3 texel, so a linear lookup differs by that times the texel step; a nearest lookup exactly
# on a texel boundary may pick either texel, so a few pixels may differ by a whole step.
CONDITIONS = {"linear": ["p99 > 0.0001", "max_abs > 0.001"], "nearest": ["p99 > 0.0001", "over(0.01) > 0.001"]}

# Step 1: the vertices (position x, y, z, then s, t) and the indices, as in the lecture.
VERTICES = np.array([-0.5, 0.5, 0.0, 0.0, 1.0,   # top left
                     0.5, 0.5, 0.0, 1.0, 1.0,    # top right
                     -0.5, -0.5, 0.0, 0.0, 0.0,  # bottom left
                     0.5, -0.5, 0.0, 1.0, 0.0],  # bottom right
                    dtype=np.float32)
INDICES = np.array([0, 2, 1, 1, 2, 3], dtype=np.uint8)
UV_FROM, UV_TO = -0.5, 1.5  # the texture coordinates span this on both axes

VERTEX_SHADER = """#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec2 texcoord;
uniform mat4 clip_from_world;
out vec2 uv;
void main() {
    uv = texcoord;
    gl_Position = clip_from_world * vec4(position, 1.0);
}
"""
FRAGMENT_SHADER = """#version 330 core
in vec2 uv;
uniform sampler2D image;
out vec4 color;
void main() { color = vec4(texture(image, uv).rgb, 1.0); }
"""

GL_WRAP = {"repeat": gl.GL_REPEAT, "mirrored_repeat": gl.GL_MIRRORED_REPEAT,
           "clamp_to_edge": gl.GL_CLAMP_TO_EDGE, "clamp_to_border": gl.GL_CLAMP_TO_BORDER}
GL_FILTER = {"nearest": gl.GL_NEAREST, "linear": gl.GL_LINEAR}


def read_scene(path):
    """The scene file as a dict (its // comment lines dropped)."""
    with open(path) as f:
        return json.loads("\n".join(line for line in f if not line.lstrip().startswith("//")))


def case_scene(base, folder, wrap, filt):
    """The scene of one case: the quad unlit, with this wrap mode and filter."""
    s = json.loads(json.dumps(base))
    s["image"] = {"width": SIZE, "height": SIZE, "background": [0, 0, 0]}
    texture = dict(next(iter(s["materials"].values()))["texture"])
    texture.update(wrap_s=wrap, wrap_t=wrap, min_filter=filt, mag_filter=filt,
                   file=os.path.join(os.path.dirname(os.path.abspath(SCENE)), texture["file"]))
    s["materials"] = {"crate": {"ambient": [1, 1, 1], "diffuse": [0, 0, 0], "specular": [0, 0, 0],
                                "texture": texture}}
    s["lights"] = [{"type": "ambient", "color": [1, 1, 1]}]
    quad = s["objects"][0]
    quad["uvs"] = [[UV_FROM + (UV_TO - UV_FROM) * u for u in uv] for uv in quad["uvs"]]
    path = os.path.join(folder, f"quad-{wrap}-{filt}.json")
    with open(path, "w") as f:
        json.dump(s, f)
    return path, texture


def load_texels(file):
    """The picture as linear float RGBA, rows bottom first (GL's order): decoded from sRGB here,
    since 8-bit sRGB textures are filtered less exactly by drivers (docs/python.md)."""
    codes = np.asarray(PILImage.open(file).convert("RGB"), dtype=np.float64) / 255.0
    linear = np.where(codes <= 0.04045, codes / 12.92, ((codes + 0.055) / 1.055) ** 2.4)
    rgba = np.dstack([linear, np.ones(linear.shape[:2])]).astype(np.float32)
    return np.flipud(rgba).copy()


def draw(scene, texture, wrong):
    """Steps 2 to 9 of the lecture: buffers, texture, shaders, one draw; the picture, top row first."""
    vertices = VERTICES.reshape(4, 5).copy()
    vertices[:, 3:] = UV_FROM + (UV_TO - UV_FROM) * vertices[:, 3:]
    if wrong:
        vertices[:, [3, 4]] = vertices[:, [4, 3]]
    vao = gl.glGenVertexArrays(1)
    gl.glBindVertexArray(vao)
    vbo, ebo = gl.glGenBuffers(2)
    gl.glBindBuffer(gl.GL_ARRAY_BUFFER, vbo)
    gl.glBufferData(gl.GL_ARRAY_BUFFER, vertices.nbytes, vertices, gl.GL_STATIC_DRAW)
    gl.glBindBuffer(gl.GL_ELEMENT_ARRAY_BUFFER, ebo)
    gl.glBufferData(gl.GL_ELEMENT_ARRAY_BUFFER, INDICES.nbytes, INDICES, gl.GL_STATIC_DRAW)
    stride = 5 * 4
    gl.glVertexAttribPointer(0, 3, gl.GL_FLOAT, gl.GL_FALSE, stride, gl.ctypes.c_void_p(0))
    gl.glEnableVertexAttribArray(0)
    gl.glVertexAttribPointer(1, 2, gl.GL_FLOAT, gl.GL_FALSE, stride, gl.ctypes.c_void_p(12))
    gl.glEnableVertexAttribArray(1)

    tex = gl.glGenTextures(1)
    gl.glBindTexture(gl.GL_TEXTURE_2D, tex)
    for axis in (gl.GL_TEXTURE_WRAP_S, gl.GL_TEXTURE_WRAP_T):
        gl.glTexParameteri(gl.GL_TEXTURE_2D, axis, GL_WRAP[texture["wrap_s"]])
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MIN_FILTER, GL_FILTER[texture["min_filter"]])
    gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MAG_FILTER, GL_FILTER[texture["mag_filter"]])
    gl.glTexParameterfv(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_BORDER_COLOR, np.array([0, 0, 0, 1], np.float32))
    texels = load_texels(texture["file"])
    gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGBA32F, texels.shape[1], texels.shape[0], 0, gl.GL_RGBA,
                    gl.GL_FLOAT, texels)

    prog = gl_headless.program(VERTEX_SHADER, FRAGMENT_SHADER)
    gl.glUseProgram(prog)
    clip_from_world = (scene.projection @ scene.view).astype(np.float32)
    gl.glUniformMatrix4fv(gl.glGetUniformLocation(prog, "clip_from_world"), 1, gl.GL_TRUE, clip_from_world)
    gl.glUniform1i(gl.glGetUniformLocation(prog, "image"), 0)

    gl.glClearColor(0, 0, 0, 1)
    gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
    gl.glDrawElements(gl.GL_TRIANGLES, len(INDICES), gl.GL_UNSIGNED_BYTE, None)
    gl.glFinish()
    gl.glDeleteTextures([tex])
    gl.glDeleteBuffers(2, [vbo, ebo])
    gl.glDeleteVertexArrays(1, [vao])
    gl.glDeleteProgram(prog)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wrong", action="store_true", help="swap s and t (must fail every case)")
    ap.add_argument("--scene", default=SCENE, help="the scene (default scenes/textured-quad.json)")
    args = ap.parse_args()
    shadediff.load_scene(args.scene)  # bad input: the loader's one line, exit 2
    base = read_scene(args.scene)
    context = gl_headless.Context(SIZE, SIZE)
    failed = 0
    with tempfile.TemporaryDirectory() as folder:
        for wrap in WRAPS:
            for filt in FILTERS:
                path, texture = case_scene(base, folder, wrap, filt)
                scene = shadediff.load_scene(path)
                draw(scene, texture, args.wrong)
                mine = context.read()
                ref = shadediff.ray(scene)
                report = shadediff.compare(ref, mine, fail_on=CONDITIONS[filt], maps=False)
                worst = report["largest_error"] or {"error": 0, "x": "-", "y": "-"}
                print(f"{wrap:16} {filt:8} {report['verdict']:5} mae {report['metrics']['mae']:.2e}  "
                      f"p99 {report['metrics']['p99']:.2e}  largest {worst['error']:.3g} at "
                      f"({worst['x']}, {worst['y']})")
                failed += report["verdict"] == "FAIL"
    context.close()
    print(f"{failed} of {len(WRAPS) * len(FILTERS)} cases failed")
    return 1 if failed else 0


if __name__ == "__main__":
    gl_headless.main(main)
