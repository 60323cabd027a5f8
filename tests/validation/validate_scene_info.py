#!/usr/bin/env python3
"""`shadediff info SCENE --json` on every scene in scenes/ against the schema kept in the
repository (docs/schema/scene-info-v1.schema.json), with python3-jsonschema, plus facts the schema
cannot state: the matrices are glm's lookAt and perspective (recomputed here with numpy), the counts
add up, and a document with a wrong field is refused (so the check can fail)."""
import copy
import json
import pathlib
import subprocess
import sys

import jsonschema
import numpy as np

import common


def look_at(eye, target, up):
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = [-s @ eye, -u @ eye, f @ eye]
    return m


def perspective(fovy_deg, aspect, near, far):
    t = np.tan(np.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = 1 / (aspect * t)
    m[1, 1] = 1 / t
    m[2, 2] = -(far + near) / (far - near)
    m[3, 2] = -1
    m[2, 3] = -2 * far * near / (far - near)
    return m


def column_major(a):
    return np.array(a, dtype=float).reshape(4, 4).T  # element k is column k // 4, row k % 4


def main():
    args = common.required_options('shadediff', 'schema', 'scenes')
    schema = json.loads(pathlib.Path(args.schema).read_text())
    validator = jsonschema.Draft202012Validator(schema)
    scenes = sorted(pathlib.Path(args.scenes).glob("*.json"))
    if not scenes:
        sys.exit(f"no scenes in {args.scenes}")
    failures = 0
    for scene in scenes:
        out = subprocess.run([args.shadediff, "info", str(scene), "--json"], capture_output=True, text=True)
        if out.returncode != 0:
            print(f"{scene.name}: exit {out.returncode}: {out.stderr.strip()}")
            failures += 1
            continue
        doc = json.loads(out.stdout)
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
        for e in errors:
            print(f"{scene.name}: {'/'.join(map(str, e.path))}: {e.message}")
        failures += len(errors)
        cam = doc["camera"]
        v = look_at(np.array(cam["eye"]), np.array(cam["target"]), np.array(cam["up"]))
        p = perspective(cam["fovy"], doc["image"]["width"] / doc["image"]["height"], cam["near"], cam["far"])
        for name, want in (("view_from_world", v), ("clip_from_view", p)):
            got = column_major(cam[name])
            if not np.allclose(got, want, rtol=1e-5, atol=1e-6):
                print(f"{scene.name}: camera/{name} is not glm's matrix:\n{got}\nwant\n{want}")
                failures += 1
        if sum(o["triangles"] for o in doc["objects"]) != doc["triangles"]:
            print(f"{scene.name}: object triangles do not add up to {doc['triangles']}")
            failures += 1
        for o in doc["objects"]:
            for m in o["materials"] + ([o["material"]] if o["material"] is not None else []):
                if m >= len(doc["materials"]):
                    print(f"{scene.name}: object {o['id']} names material {m} of {len(doc['materials'])}")
                    failures += 1
        # The schema refuses what it should: an unknown light type, a missing matrix entry.
        bad = copy.deepcopy(doc)
        bad["lights"].append({"type": "area"})
        bad["camera"]["view_from_world"] = bad["camera"]["view_from_world"][:15]
        if validator.is_valid(bad):
            print(f"{scene.name}: the schema accepted a document with an unknown light and a 15-number matrix")
            failures += 1
        print(f"{scene.name}: {len(doc['objects'])} objects, {len(doc['lights'])} lights checked")
    if failures:
        sys.exit(f"{failures} problem(s)")


if __name__ == "__main__":
    main()
