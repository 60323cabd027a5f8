"""The lecture's lighting shaders in PyOpenGL: Phong (per fragment) or Gouraud (per vertex)
shading of scenes/default.json, drawn headless from the triangles shadediff exports (the lecture's
OBJ loader reads them) and graded against shadediff's reference in the same mode.

    PYTHONPATH=build/cli python3 examples/pyopengl/lighting.py [--shading phong|gouraud] [--wrong]

--wrong shades per vertex where per-fragment (Phong) shading is asked: it must fail, with its
largest error inside the reference's specular highlight. Exit 0 on a pass, 1 on a failure, 2 on bad input, 3 without a GL context."""
import argparse
import os
import tempfile

import gl_headless  # first: it selects PyOpenGL's EGL platform
import numpy as np
from OpenGL import GL as gl

import shadediff

HERE = os.path.dirname(os.path.abspath(__file__))
SCENE = os.path.join(HERE, "..", "..", "scenes", "default.json")
WIDTH, HEIGHT = 128, 96
# raster against ray on the same mesh agrees to ~3e-5 (docs/external.md); away from silhouettes.
CONDITIONS = ["max_abs > 0.0005", "mae > 0.00005"]

# The model of docs/shading-model.md for ambient, point and distant lights (Phong's R.V).
LIGHTING = """
struct Light { int type; vec3 position; vec3 direction; vec3 diffuse; vec3 specular; vec3 attenuation; };
uniform Light lights[8];
uniform int light_count;
uniform vec3 ambient_light;
uniform vec3 eye;
uniform vec3 ka, kd, ks, ke;
uniform float shininess;
vec3 shade(vec3 P, vec3 N) {
    vec3 V = normalize(eye - P);
    vec3 I = ke + ka * ambient_light;
    for (int i = 0; i < light_count; ++i) {
        vec3 L = lights[i].type == 2 ? -lights[i].direction : normalize(lights[i].position - P);
        float att = 1.0;
        if (lights[i].type == 1) {
            float d = length(lights[i].position - P);
            vec3 k = lights[i].attenuation;
            att = 1.0 / (k.x + k.y * d + k.z * d * d);
        }
        float NdotL = dot(N, L);
        vec3 R = 2.0 * NdotL * N - L;
        float base = dot(R, V);
        float s = (NdotL > 0.0 && base > 0.0) ? (shininess == 0.0 ? 1.0 : pow(base, shininess)) : 0.0;
        I += att * (kd * lights[i].diffuse * max(NdotL, 0.0) + ks * lights[i].specular * s);
    }
    return I;
}
"""
PHONG_VS = """#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 clip_from_world;
out vec3 P; out vec3 N;
void main() { P = position; N = normal; gl_Position = clip_from_world * vec4(position, 1.0); }
"""
PHONG_FS = "#version 330 core\n" + LIGHTING + """
in vec3 P; in vec3 N;
out vec4 color;
void main() {
    vec3 n = normalize(N);
    if (dot(n, eye - P) < 0.0) n = -n;  // two-sided (the scene's default)
    color = vec4(shade(P, n), 1.0);
}
"""
GOURAUD_VS = "#version 330 core\n" + LIGHTING + """
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 clip_from_world;
out vec3 C;
void main() { C = shade(position, normalize(normal)); gl_Position = clip_from_world * vec4(position, 1.0); }
"""
GOURAUD_FS = """#version 330 core
in vec3 C;
out vec4 color;
void main() { color = vec4(C, 1.0); }
"""


def load_obj(path):
    """The lecture's OBJ loader, for triangles with v/vt/vn indices: per material, the vertex rows
    (position, normal); and the materials of the .mtl beside it."""
    v, vn, groups, current = [], [], {}, None
    with open(path) as f:
        for line in f:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                v.append([float(x) for x in w[1:4]])
            elif w[0] == "vn":
                vn.append([float(x) for x in w[1:4]])
            elif w[0] == "usemtl":
                current = w[1]
            elif w[0] == "f":
                for corner in w[1:4]:
                    i, _, n = corner.split("/")
                    groups.setdefault(current, []).append(v[int(i) - 1] + vn[int(n) - 1])
    materials, name = {}, None
    with open(os.path.splitext(path)[0] + ".mtl") as f:
        for line in f:
            w = line.split()
            if w and w[0] == "newmtl":
                name = w[1]
                materials[name] = {}
            elif w and w[0] in ("Ka", "Kd", "Ks", "Ke", "Ns"):
                materials[name][w[0]] = [float(x) for x in w[1:]]
    return {k: np.array(rows, np.float32) for k, rows in groups.items()}, materials


def draw(scene, groups, materials, per_vertex):
    prog = gl_headless.program(GOURAUD_VS, GOURAUD_FS) if per_vertex else gl_headless.program(PHONG_VS, PHONG_FS)
    gl.glUseProgram(prog)
    u = lambda name: gl.glGetUniformLocation(prog, name)  # noqa: E731
    gl.glUniformMatrix4fv(u("clip_from_world"), 1, gl.GL_TRUE, (scene.projection @ scene.view).astype(np.float32))
    gl.glUniform3f(u("eye"), *scene["camera"]["eye"])
    ambient = np.zeros(3)
    lights = [l for l in scene["lights"] if l["type"] != "ambient"]
    for l in scene["lights"]:
        if l["type"] == "ambient":
            ambient += l["color"]
        elif l["type"] == "spot":
            raise SystemExit("lighting.py: spot lights are not in this example's shader")
    gl.glUniform3f(u("ambient_light"), *ambient)
    gl.glUniform1i(u("light_count"), len(lights))
    for i, l in enumerate(lights):
        gl.glUniform1i(u(f"lights[{i}].type"), 1 if l["type"] == "point" else 2)
        for key in ("position", "direction", "diffuse", "specular", "attenuation"):
            if key in l:
                gl.glUniform3f(u(f"lights[{i}].{key}"), *l[key])
    gl.glEnable(gl.GL_DEPTH_TEST)
    gl.glClearColor(*scene["image"]["background"], 1)
    gl.glClear(gl.GL_COLOR_BUFFER_BIT | gl.GL_DEPTH_BUFFER_BIT)
    for name, rows in groups.items():
        m = materials[name]
        for key in ("Ka", "Kd", "Ks", "Ke"):
            gl.glUniform3f(u(key.lower()), *m[key])
        gl.glUniform1f(u("shininess"), m["Ns"][0])
        vao = gl.glGenVertexArrays(1)
        gl.glBindVertexArray(vao)
        vbo = gl.glGenBuffers(1)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, vbo)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, rows.nbytes, rows, gl.GL_STATIC_DRAW)
        gl.glVertexAttribPointer(0, 3, gl.GL_FLOAT, gl.GL_FALSE, 24, gl.ctypes.c_void_p(0))
        gl.glEnableVertexAttribArray(0)
        gl.glVertexAttribPointer(1, 3, gl.GL_FLOAT, gl.GL_FALSE, 24, gl.ctypes.c_void_p(12))
        gl.glEnableVertexAttribArray(1)
        gl.glDrawArrays(gl.GL_TRIANGLES, 0, len(rows))
        gl.glDeleteBuffers(1, [vbo])
        gl.glDeleteVertexArrays(1, [vao])
    gl.glFinish()


def interior(object_ids):
    """Pixels whose object id equals their four neighbours': away from silhouettes, where coverage
    of one pixel may differ between any two renderers."""
    o = object_ids
    keep = np.zeros(o.shape, np.float32)
    c = o[1:-1, 1:-1]
    keep[1:-1, 1:-1] = (c == o[:-2, 1:-1]) & (c == o[2:, 1:-1]) & (c == o[1:-1, :-2]) & (c == o[1:-1, 2:])
    return keep


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shading", choices=["phong", "gouraud"], default="phong")
    ap.add_argument("--wrong", action="store_true", help="shade per vertex where phong is asked (must fail)")
    ap.add_argument("--scene", default=SCENE)
    args = ap.parse_args()
    scene = shadediff.load_scene(args.scene).resized(WIDTH, HEIGHT)
    with tempfile.TemporaryDirectory() as folder:
        shadediff.export(scene, os.path.join(folder, "scene.obj"))
        groups, materials = load_obj(os.path.join(folder, "scene.obj"))
    context = gl_headless.Context(WIDTH, HEIGHT)
    draw(scene, groups, materials, per_vertex=args.shading == "gouraud" or args.wrong)
    mine = context.read()
    context.close()
    ref = shadediff.ray(scene, shading=args.shading)
    report = shadediff.compare(ref, mine, fail_on=CONDITIONS, mask_image=interior(ref["object"]))
    worst = report["largest_error"]
    spec = ref["specular"].sum(axis=2)
    in_highlight = bool(worst) and spec[worst["y"], worst["x"]] >= 0.1 * spec.max()
    print(f"{args.shading}{' (wrong: per vertex)' if args.wrong else ''}: {report['verdict']}  "
          f"mae {report['metrics']['mae']:.2e}  max_abs {report['metrics']['max_abs']:.2e}"
          + (f"  largest at ({worst['x']}, {worst['y']}){' in the highlight' if in_highlight else ''}" if worst else ""))
    for c in report["conditions"]:
        print(f"  {c['kind']} when {c['condition']}: {c['value']:.3g}{'  <- triggered' if c['triggered'] else ''}")
    return 1 if report["verdict"] == "FAIL" else 0


if __name__ == "__main__":
    gl_headless.main(main)
