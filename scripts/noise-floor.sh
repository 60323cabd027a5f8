#!/usr/bin/env bash
# The noise floor behind docs/cli.md's recommended conditions ("Recommended conditions"): scenes/default.json
# at 160 x 120 (or WIDTH x HEIGHT) rendered by ray and raster, compared case by case; prints one row per case.
# Usage: scripts/noise-floor.sh [path/to/shadediff [WIDTH HEIGHT]]   (default build/cli/shadediff; needs python3)
set -euo pipefail
exe=$(realpath "${1:-build/cli/shadediff}")
scene=$(realpath scenes/default.json)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
width=${2:-160}
height=${3:-120}
size=(--width "$width" --height "$height")
# Variants of the scene: the camera moved sideways by half a pixel at the target's distance, and
# every light 1% dimmer.
python3 - "$scene" "$height" <<'PY'
import json, math, re, sys
text = re.sub(r'^\s*//.*$', '', open(sys.argv[1]).read(), flags=re.M)
s = json.loads(text)
c = s["camera"]
eye, target = c["eye"], c["target"]
f = [t - e for t, e in zip(target, eye)]
d = math.sqrt(sum(x * x for x in f))
up = c["up"]
r = [f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]]
rl = math.sqrt(sum(x * x for x in r))
step = 0.5 * 2 * d * math.tan(math.radians(c["fovy"]) / 2) / int(sys.argv[2])  # half a pixel of the image
shifted = json.loads(json.dumps(s))
shifted["camera"]["eye"] = [e + step * x / rl for e, x in zip(eye, r)]
shifted["camera"]["target"] = [t + step * x / rl for t, x in zip(target, r)]
json.dump(shifted, open("shifted.json", "w"))
dim = json.loads(json.dumps(s))
for light in dim["lights"]:
    light["color"] = [0.99 * v for v in light["color"]]
json.dump(dim, open("dim.json", "w"))
PY
"$exe" ray "$scene" -o exact.exr "${size[@]}" 2>/dev/null
for m in phong gouraud flat; do
    "$exe" ray "$scene" -o ray-$m.exr --shading $m "${size[@]}" 2>/dev/null
    "$exe" raster "$scene" -o raster-$m.exr --shading $m "${size[@]}" 2>/dev/null
done
"$exe" ray shifted.json -o shifted.exr "${size[@]}" 2>/dev/null
"$exe" ray dim.json -o dim.exr "${size[@]}" 2>/dev/null
row() { # NAME REF TEST
    "$exe" compare "$2" "$3" --mask interior --json - --warn-on 'over(0.01) > 2' --warn-on 'over(0.05) > 2' \
        --warn-on 'over(0.1) > 2' | python3 -c '
import json, sys
j = json.load(sys.stdin); m = j["metrics"]; o = [c["value"] for c in j["conditions"]]
f = lambda v: "-" if v is None else "%.3g" % v
print("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (sys.argv[1], f(m["flip"]), f(m["mae"]), f(m["max_abs"]),
      f(m["p99"]), f(o[0]), f(o[1]), f(o[2]), f(j.get("specular_loss"))))' "$1"
}
echo "| case | flip | mae | max_abs | p99 | over(0.01) | over(0.05) | over(0.1) | specular_loss |"
echo "|---|---|---|---|---|---|---|---|---|"
for m in phong gouraud flat; do row "raster $m vs ray $m (same mesh)" ray-$m.exr raster-$m.exr; done
row "ray phong (mesh) vs ray exact" exact.exr ray-phong.exr
row "raster gouraud vs ray exact" exact.exr raster-gouraud.exr
row "ray exact vs half-pixel camera shift" exact.exr shifted.exr
row "ray exact vs lights 1% dimmer" exact.exr dim.exr
