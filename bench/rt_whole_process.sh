#!/usr/bin/env bash
# The ray caster's benchmark, one run on one scene and camera; figures go into
# docs/performance.md, "Ray caster". Needs python3, hyperfine, GNU time (/usr/bin/time) and, for
# (d), Embree's `viewer` (Debian embree-tools; run under xvfb-run when it wants a display).
#
#   bench/rt_whole_process.sh [BUILD_DIR [ROUNDS]]     (default: build, 5 rounds)
#
# Environment: RT_BENCH_ROUNDS_ONLY=1 skips steps 2-4 (only the interleaved rounds of step 5);
# RT_BENCH_BASELINE=path/to/another/rt_primary_bench (say, built from an earlier commit) runs in
# every round too, right after this build's, and its render phase is reported against this one's.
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
#    rtcIntersect16 loop, (c) rt::render phong render phase, colour / every AOV, (c) / (b) frame by
#    frame (15 alternating pairs of one frame each: the steadier form of that ratio), (e) rt::render
#    exact on the analytic sphere, torus and cylinder of bench/tools/primary_scene.json) and then (d)
#    Embree's viewer --benchmark on the same OBJ, camera and size. The machine may be shared, so
#    every ratio is taken within each round (measured back to back) and reported as the median of
#    the per-round ratios with their spread (lowest and highest), beside the median of each figure;
#    one round's ratio is not a result.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
rounds=${2:-5}
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "rt_whole_process.sh: error: ROUNDS: $rounds: not a positive whole number" >&2; exit 2; }
((rounds >= 5)) || echo "rt_whole_process.sh: warning: $rounds rounds: the protocol asks for at least 5" >&2
shadediff=$build/cli/shadediff
bench=$build/bench/rt_primary_bench
baseline=${RT_BENCH_BASELINE:-}
for f in "$shadediff" "$bench" ${baseline:+"$baseline"}; do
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
has() { grep -qw "$1" /proc/cpuinfo && echo yes || echo no; }
echo "$(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p'), $(free -g | awk '/Mem:/ {print $2}') GB, AVX2: $(has avx2), AVX-512: $(has avx512f)"

png_kb=0 exr_kb=0
if [[ -z ${RT_BENCH_ROUNDS_ONLY:-} ]]; then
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
fi

# Embree's viewer: --benchmark SKIP FRAMES renders without a window and prints
# BENCHMARK_RENDER_MRAYPS_AVG; -o writes the last frame (a check that it saw the sphere).
viewer_cmd=()
if [[ -n $viewer ]]; then
    viewer_cmd=("$viewer" -i sphere_1m.obj -c camera.txt -o viewer.ppm --benchmark 2 10)
    if ! "${viewer_cmd[@]}" >viewer.txt 2>&1; then
        command -v xvfb-run >/dev/null && viewer_cmd=(xvfb-run -a "${viewer_cmd[@]}")
    fi
    if [[ -z ${RT_BENCH_ROUNDS_ONLY:-} ]]; then
        viewer_kb=$(peak "${viewer_cmd[@]}")
        echo "viewer:                 $((viewer_kb / 1024)) MiB"
    fi
else
    echo "viewer: not installed (apt-get install embree-tools), (d) skipped"
fi

echo "== $rounds rounds: rt_primary_bench${baseline:+, the baseline}, then viewer (load: $(cut -d' ' -f1-3 /proc/loadavg))"
for ((r = 1; r <= rounds; ++r)); do
    SHADEDIFF_BENCH_SCENE=$tmp/bench_scene.json "$bench" --benchmark_format=json \
        --benchmark_out="bench_$r.json" --benchmark_out_format=json >/dev/null 2>bench_$r.err
    if [[ -n $baseline ]]; then
        SHADEDIFF_BENCH_SCENE=$tmp/bench_scene.json "$baseline" --benchmark_filter='BM_RenderPhong' \
            --benchmark_format=json --benchmark_out="base_$r.json" --benchmark_out_format=json >/dev/null 2>base_$r.err
    fi
    if ((${#viewer_cmd[@]})); then
        "${viewer_cmd[@]}" >"viewer_$r.txt" 2>&1
    fi
    echo "round $r done (load: $(cut -d' ' -f1-3 /proc/loadavg))"
done

ROUNDS=$rounds PNG_KB=$png_kb EXR_KB=$exr_kb python3 - <<'EOF'
import json, os, re, statistics

rounds = int(os.environ["ROUNDS"])
def med(xs):
    return statistics.median(xs) if xs else float("nan")

rows = {"a": [], "b": [], "c": [], "c_aov": [], "e": [], "e_torus": [], "e_cylinder": [], "d": [], "whole": [], "base": []}
pairs = []  # per round: BM_RenderOverBare's median (c) / (b) of its frame pairs, lowest, highest
sizes = {}
for r in range(1, rounds + 1):
    data = json.load(open("bench_%d.json" % r))
    def find(prefix):  # names carry Google Benchmark's suffixes (/min_time:..., /real_time)
        return next(b for b in data["benchmarks"] if b["name"].startswith(prefix))
    rows["a"].append(find("BM_Intersect1/")["Mrays"])
    rows["b"].append(find("BM_Intersect16/")["Mrays"])
    rows["c"].append(find("BM_RenderPhong/aovs:0/")["Mrays"])
    rows["c_aov"].append(find("BM_RenderPhong/aovs:1/")["Mrays"])
    rows["whole"].append(find("BM_RenderPhong/aovs:0/").get("Mrays_whole", float("nan")))
    for key, shape in (("e", 0), ("e_torus", 1), ("e_cylinder", 2)):
        exact = [b for b in data["benchmarks"] if b["name"].startswith("BM_RenderExactAnalytic/shape:%d/" % shape)]
        if exact:
            rows[key].append(exact[0]["Mrays"])
    if os.path.exists("base_%d.json" % r):
        base = json.load(open("base_%d.json" % r))
        rows["base"].append(next(b for b in base["benchmarks"] if b["name"].startswith("BM_RenderPhong/aovs:0/"))["Mrays"])
    over = [b for b in data["benchmarks"] if b["name"].startswith("BM_RenderOverBare")]
    if over:
        pairs.append((over[0]["c_over_b"], over[0]["c_over_b_lo"], over[0]["c_over_b_hi"]))
    sizes = find("BM_SceneBytes")
    if os.path.exists("viewer_%d.txt" % r):
        m = re.search(r"BENCHMARK_RENDER_MRAYPS_AVG ([0-9.]+)", open("viewer_%d.txt" % r).read())
        if m:
            rows["d"].append(float(m.group(1)))

print("== throughput, Mrays/s (median of %d rounds; per-round figures in brackets)" % rounds)
names = {"a": "(a) rtcIntersect1 loop", "b": "(b) rtcIntersect16 coherent loop",
         "c": "(c) rt::render phong, colour", "c_aov": "(c) rt::render phong, every AOV",
         "e": "(e) rt::render exact, analytic sphere", "e_torus": "(e) rt::render exact, analytic torus",
         "e_cylinder": "(e) rt::render exact, analytic cylinder", "d": "(d) Embree viewer --benchmark",
         "whole": "(c) colour, frame allocation included", "base": "baseline (c) colour, as it counts"}
for k, label in names.items():
    if not rows[k]:
        continue
    print("%-34s %7.2f   [%s]" % (label, med(rows[k]), ", ".join("%.2f" % v for v in rows[k])))

def ratio(num, den, invert=False):
    """The median of the per-round ratios num/den, with the lowest and the highest."""
    q = [(d / n if invert else n / d) for n, d in zip(rows[num], rows[den])]
    return med(q), min(q), max(q)
def report(label, num, den, target=None, invert=False, at_most=False):
    """target: the median must be at least this (at_most: at most)."""
    if not rows[num] or not rows[den]:
        return
    m, lo, hi = ratio(num, den, invert)
    verdict = "" if target is None else ("  met" if (m <= target if at_most else m >= target) else "  MISSED")
    print("%-40s %5.2f x  [%.2f .. %.2f over %d rounds]%s" % (label, m, lo, hi, len(rows[num]), verdict))
print("== ratios: median of the per-round ratios [lowest .. highest]")
report("target (c) colour >= 2.5 x (d) viewer:", "c", "d", 2.5)
report("(c) colour / (b), separate benchmarks:", "c", "b")
if pairs:
    m = med([p[0] for p in pairs])
    print("%-40s %5.2f x  [%.2f .. %.2f: the rounds' medians; single pairs %.2f .. %.2f]%s"
          % ("target (c) colour >= 0.8 x (b), by frame:", m, min(p[0] for p in pairs), max(p[0] for p in pairs),
             min(p[1] for p in pairs), max(p[2] for p in pairs), "  met" if m >= 0.8 else "  MISSED"))
report("target (c) every AOV >= 0.6 x (c) colour:", "c_aov", "c", 0.6)
report("target (e) exact sphere / (c) phong, time per ray <= 1.5:", "c", "e", 1.5, at_most=True)
report("target (e) exact torus / (c) phong, time per ray <= 1.5:", "c", "e_torus", 1.5, at_most=True)
report("target (e) exact cylinder / (c) phong, time per ray <= 1.5:", "c", "e_cylinder", 1.5, at_most=True)
report("(c) colour / baseline, both whole:", "whole", "base")
report("(b) / (a):", "b", "a")
if not sizes or not int(os.environ["PNG_KB"]):
    raise SystemExit(0)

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
