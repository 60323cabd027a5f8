#!/usr/bin/env bash
# The ray caster's benchmark (issue 3 item 7), one run on one scene and camera; figures go into
# docs/performance.md, "Ray caster". Needs python3, hyperfine, GNU time (/usr/bin/time) and, for
# (d), Embree's `viewer` (Debian embree-tools; run under xvfb-run when it wants a display).
#
#   bench/rt_whole_process.sh [BUILD_DIR [ROUNDS]]     (default: build, 3 rounds)
#
# 1. bench/tools/make_bench_scene.py writes the scene into a temporary folder: a 1,000,000-triangle
#    sphere OBJ, bench_scene.json (1920x1080, four light types), camera.txt (the same camera as
#    viewer options).
# 2. `shadediff ray --stats` once colour only (PNG) and once every AOV (EXR): load, BVH, render,
#    Mrays/s of one process.
# 3. hyperfine: the whole process, `shadediff ray bench_scene.json -o x.png --shading phong` and
#    `-o x.exr` (every AOV).
# 4. /usr/bin/time -v: peak resident memory of both, and of the viewer.
# 5. ROUNDS rounds, each: rt_primary_bench once ((a) rtcIntersect1 loop, (b) coherent
#    rtcIntersect16 loop, (c) rt::render phong render phase, colour / every AOV) and then (d)
#    Embree's viewer --benchmark on the same OBJ, camera and size. The machine may be shared, so
#    the ratios are taken within each round (measured back to back) and the median over rounds
#    is reported, beside the median of each figure.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
rounds=${2:-3}
shadediff=$build/cli/shadediff
bench=$build/bench/rt_primary_bench
for f in "$shadediff" "$bench"; do
    [[ -x $f ]] || { echo "rt_whole_process.sh: error: $f: not built (ninja -C $build shadediff rt_primary_bench)" >&2; exit 2; }
done
for tool in python3 hyperfine /usr/bin/time; do
    command -v "$tool" >/dev/null || { echo "rt_whole_process.sh: error: $tool: not installed" >&2; exit 2; }
done
viewer=$(command -v viewer || true) # embree-tools: `dpkg -L embree-tools | grep bin/viewer`

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$root/bench/tools/make_bench_scene.py" "$tmp"
cd "$tmp"
ray_png=("$shadediff" ray bench_scene.json -o x.png --shading phong)
ray_exr=("$shadediff" ray bench_scene.json -o x.exr --shading phong)

echo "== machine"
echo "$(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p'), $(free -g | awk '/Mem:/ {print $2}') GB"

echo "== shadediff ray --stats, colour only (PNG)"
"${ray_png[@]}" --stats
echo "== shadediff ray --stats, every AOV (EXR)"
"${ray_exr[@]}" --stats

echo "== whole process (hyperfine)"
hyperfine --warmup 1 --runs 5 --export-json hyperfine.json "${ray_png[*]}" "${ray_exr[*]}"

echo "== peak memory (/usr/bin/time -v)"
peak() { # peak resident set of a command, kB
    /usr/bin/time -v "$@" 2>time.txt >/dev/null || { cat time.txt >&2; return 1; }
    sed -n 's/.*Maximum resident set size (kbytes): //p' time.txt
}
png_kb=$(peak "${ray_png[@]}")
exr_kb=$(peak "${ray_exr[@]}")
echo "shadediff ray -o x.png: $((png_kb / 1024)) MiB"
echo "shadediff ray -o x.exr: $((exr_kb / 1024)) MiB"

# Embree's viewer: --benchmark SKIP FRAMES renders without a window and prints
# BENCHMARK_RENDER_MRAYPS_AVG; -o writes the last frame (a check that it saw the sphere).
viewer_cmd=()
if [[ -n $viewer ]]; then
    viewer_cmd=("$viewer" -i sphere_1m.obj -c camera.txt -o viewer.ppm --benchmark 2 10)
    if ! "${viewer_cmd[@]}" >viewer.txt 2>&1; then
        command -v xvfb-run >/dev/null && viewer_cmd=(xvfb-run -a "${viewer_cmd[@]}")
    fi
    viewer_kb=$(peak "${viewer_cmd[@]}")
    echo "viewer:                 $((viewer_kb / 1024)) MiB"
else
    echo "viewer: not installed (apt-get install embree-tools), (d) skipped"
fi

echo "== $rounds rounds: rt_primary_bench, then viewer"
for ((r = 1; r <= rounds; ++r)); do
    SHADEDIFF_BENCH_SCENE=$tmp/bench_scene.json "$bench" --benchmark_format=json \
        --benchmark_out="bench_$r.json" --benchmark_out_format=json >/dev/null 2>bench_$r.err
    if ((${#viewer_cmd[@]})); then
        "${viewer_cmd[@]}" >"viewer_$r.txt" 2>&1
    fi
    echo "round $r done"
done

ROUNDS=$rounds PNG_KB=$png_kb EXR_KB=$exr_kb python3 - <<'EOF'
import json, os, re, statistics

rounds = int(os.environ["ROUNDS"])
def med(xs):
    return statistics.median(xs) if xs else float("nan")

rows = {"a": [], "b": [], "c": [], "c_aov": [], "d": []}
sizes = {}
for r in range(1, rounds + 1):
    data = json.load(open("bench_%d.json" % r))
    def find(prefix):  # names carry Google Benchmark's suffixes (/min_time:..., /real_time)
        return next(b for b in data["benchmarks"] if b["name"].startswith(prefix))
    rows["a"].append(find("BM_Intersect1/")["Mrays"])
    rows["b"].append(find("BM_Intersect16/")["Mrays"])
    rows["c"].append(find("BM_RenderPhong/aovs:0/")["Mrays"])
    rows["c_aov"].append(find("BM_RenderPhong/aovs:1/")["Mrays"])
    sizes = find("BM_SceneBytes")
    if os.path.exists("viewer_%d.txt" % r):
        m = re.search(r"BENCHMARK_RENDER_MRAYPS_AVG ([0-9.]+)", open("viewer_%d.txt" % r).read())
        if m:
            rows["d"].append(float(m.group(1)))

print("== throughput, Mrays/s (median of %d rounds; per-round figures in brackets)" % rounds)
names = {"a": "(a) rtcIntersect1 loop", "b": "(b) rtcIntersect16 coherent loop",
         "c": "(c) rt::render phong, colour", "c_aov": "(c) rt::render phong, every AOV",
         "d": "(d) Embree viewer --benchmark"}
for k, label in names.items():
    print("%-34s %7.2f   [%s]" % (label, med(rows[k]), ", ".join("%.2f" % v for v in rows[k])))

def ratio(num, den):
    return med([n / d for n, d in zip(rows[num], rows[den])])
if rows["d"]:
    q = ratio("c", "d")
    print("target (c) colour >= 2 x (d):   %.2f x  %s" % (q, "met" if q >= 2 else "MISSED"))
q = ratio("c", "b")
print("target (c) colour >= 0.7 x (b): %.2f x  %s" % (q, "met" if q >= 0.7 else "MISSED"))
print("(c) every AOV / (c) colour:     %.2f x" % ratio("c_aov", "c"))
print("(b) / (a):                      %.2f x" % ratio("b", "a"))

mesh = sizes["vertex_MB"] + sizes["index_MB"]
bvh = sizes["bvh_MB"]
bound = 2 * (mesh + bvh)
png = int(os.environ["PNG_KB"]) * 1024e-6
exr = int(os.environ["EXR_KB"]) * 1024e-6
print("== memory, MB (1e6 bytes)")
print("mesh: %d triangles, %d vertices: vertex %.1f + index %.1f = %.1f; BVH %.1f (Embree's monitor)"
      % (sizes["triangles"], sizes["vertices"], sizes["vertex_MB"], sizes["index_MB"], mesh, bvh))
print("bound 2 x (%.1f + %.1f) = %.1f" % (mesh, bvh, bound))
print("peak, colour only (PNG): %.1f  %s" % (png, "met" if png <= bound else "MISSED"))
print("peak, every AOV (EXR):   %.1f  (no target; core::Frame's nine layers are 92 B/pixel = %.1f at 1920x1080)"
      % (exr, 1920 * 1080 * 92 * 1e-6))
EOF
