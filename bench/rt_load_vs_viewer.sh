#!/usr/bin/env bash
# OBJ load and BVH build of the ray caster against Embree's `viewer` on the same file
# (docs/performance.md, "Ray caster"). ROUNDS rounds (default 5), each, back to back:
#   shadediff ray bench_scene.json --stats   (load, bvh, render and write phases as it prints them)
#   viewer -i sphere_1m.obj --benchmark 0 1  (wall time of the whole process: its OBJ parse, BVH
#                                             build and one frame; it prints no phase times)
# and reports the median of the per-round ratio (shadediff load + bvh) / (viewer wall time) with its
# spread. Needs python3, GNU time (/usr/bin/time) and Embree's viewer (Debian embree-tools).
#
#   bench/rt_load_vs_viewer.sh [BUILD_DIR [ROUNDS]]
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
rounds=${2:-5}
shadediff=$build/cli/shadediff
[[ -x $shadediff ]] || { echo "rt_load_vs_viewer.sh: error: $shadediff: not built" >&2; exit 2; }
viewer=$(command -v viewer) || { echo "rt_load_vs_viewer.sh: error: viewer: not installed (embree-tools)" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$root/bench/tools/make_bench_scene.py" "$tmp" >/dev/null
cd "$tmp"
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) before the rounds"
for ((r = 1; r <= rounds; ++r)); do
    "$shadediff" ray bench_scene.json -o x.png --shading phong --stats >"ray_$r.txt" 2>&1
    /usr/bin/time -f %e -o "viewer_$r.time" "$viewer" -i sphere_1m.obj -c camera.txt --benchmark 0 1 >"viewer_$r.txt" 2>&1
done
ROUNDS=$rounds python3 - <<'PY'
import os, re, statistics
rows = []
for r in range(1, int(os.environ["ROUNDS"]) + 1):
    text = open("ray_%d.txt" % r).read()
    phase = {k: float(v) for k, v in re.findall(r"^(load|bvh)\s+([0-9.]+) s", text, re.M)}
    rows.append((phase["load"], phase["bvh"], float(open("viewer_%d.time" % r).read())))
for load, bvh, v in rows:
    print("shadediff load %6.2f s + bvh %5.2f s = %6.2f s   viewer whole process %6.2f s" % (load, bvh, load + bvh, v))
q = [(l + b) / v for l, b, v in rows]
print("(shadediff load + bvh) / viewer: median %.2f x [%.2f .. %.2f over %d rounds]"
      % (statistics.median(q), min(q), max(q), len(q)))
PY
