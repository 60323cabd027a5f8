#!/usr/bin/env bash
# Whole-process speed of `shadediff compare` against OpenImageIO's `idiff` on the same pair: the
# programs alternated run by run over ROUNDS rounds, and per pair the median of the per-round
# ratios with their range (docs/performance.md, "Comparator": the protocol).
#
#   bench/cmp_vs_idiff.sh [BUILD_DIR]        (default BUILD_DIR: build)
#
# Environment: WORK (folder for the images and results, default /tmp/shadediff-cmp-bench),
# ROUNDS (default 8), PAIRS (default "1920x1080.png 3840x2160.exr": WIDTHxHEIGHT.FORMAT each).
#
# The pair: scenes/default.json ray cast at the pair's size with --shading phong (reference) and
# --shading gouraud (test), as 8-bit sRGB PNG (RGB) or as EXR (float, every AOV as a layer: 23
# channels). Rendered once into WORK and reused (delete WORK to render again).
#
# Timed in each round, in this order on odd rounds and reversed on even ones (so a drift of the
# machine's speed within a round favours neither):
#   idiff -fail 1 -warn 1 A B                              (thresholds of 1 so it exits 0; the work is
#                                                           the same at any threshold)
#   shadediff compare A B --metric mae,rmse,psnr,max_abs   ("compare-4")
#   shadediff compare A B                                  ("compare-6": all six metrics; on the EXR
#                                                           pair also hdr_flip and the specular and
#                                                           diffuse highlight analyses)
# Targets: 1920x1080 PNG: compare-6 <= 1.0 x idiff, compare-4 <= 0.7 x; 3840x2160 EXR:
# compare-6 <= 0.8 x. Printed, and written to WORK/results.md: per pair the median wall time of
# each program, the median of the per-round ratios to idiff with the lowest and highest ratio, the
# same for the CPU time (user + system, every thread), and the load average before and after.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$here/$build ;; esac
shadediff=$build/cli/shadediff
work=${WORK:-/tmp/shadediff-cmp-bench}
rounds=${ROUNDS:-8}
pairs=${PAIRS:-1920x1080.png 3840x2160.exr}

die() { echo "cmp_vs_idiff.sh: error: $*" >&2; exit 2; }
[[ -x $shadediff ]] || die "$shadediff: not built (ninja -C $build shadediff)"
command -v idiff >/dev/null || die "idiff not found (Debian package openimageio-tools)"
command -v python3 >/dev/null || die "python3 not found"
(( rounds >= 2 )) || die "ROUNDS=$rounds: at least 2 (the protocol asks for 8)"
mkdir -p "$work"

for pair in $pairs; do
  size=${pair%.*}
  ext=${pair##*.}
  [[ $size =~ ^([0-9]+)x([0-9]+)$ && ($ext == png || $ext == exr) ]] || die "PAIRS item '$pair': WIDTHxHEIGHT.png or .exr"
  for shading in phong gouraud; do
    out=$work/$shading-$size.$ext
    [[ -s $out ]] || "$shadediff" ray "$here/scenes/default.json" -o "$out" --shading "$shading" \
      --width "${BASH_REMATCH[1]}" --height "${BASH_REMATCH[2]}"
  done
done

python3 - "$shadediff" "$work" "$rounds" $pairs <<'EOF'
import os, resource, statistics, subprocess, sys, time
shadediff, work, rounds, pairs = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4:]

def timed(cmd):
    """Wall and CPU (user + system of the child, every thread) seconds of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

load0 = os.getloadavg()[0]
lines = [f"machine: {os.cpu_count()} logical cores; load average {load0:.1f} at the start", "",
         f"{rounds} rounds, the three commands alternated in each; ratio = the median of the per-round "
         "ratios to idiff [lowest, highest]", "",
         "| pair | idiff wall (s) | compare-4 wall (s) | compare-6 wall (s) | compare-4 / idiff | compare-6 / idiff "
         "| CPU compare-4 / idiff | CPU compare-6 / idiff |",
         "|---|---|---|---|---|---|---|---|"]
for pair in pairs:
    size, ext = pair.rsplit(".", 1)
    a, b = os.path.join(work, f"phong-{size}.{ext}"), os.path.join(work, f"gouraud-{size}.{ext}")
    cmds = {"idiff": ["idiff", "-fail", "1", "-warn", "1", a, b],
            "compare-4": [shadediff, "compare", a, b, "--metric", "mae,rmse,psnr,max_abs"],
            "compare-6": [shadediff, "compare", a, b]}
    for cmd in cmds.values():  # one untimed run each: the files in the page cache
        timed(cmd)
    wall = {k: [] for k in cmds}
    cpu = {k: [] for k in cmds}
    order = list(cmds)
    for r in range(rounds):
        for k in (order if r % 2 == 0 else order[::-1]):
            w, c = timed(cmds[k])
            wall[k].append(w)
            cpu[k].append(c)
    def ratio(times, k):
        rs = [x / y for x, y in zip(times[k], times["idiff"])]
        return f"{statistics.median(rs):.2f} [{min(rs):.2f}, {max(rs):.2f}]"
    med = {k: statistics.median(v) for k, v in wall.items()}
    lines.append(f"| {size} {ext} | {med['idiff']:.3f} | {med['compare-4']:.3f} | {med['compare-6']:.3f} "
                 f"| {ratio(wall, 'compare-4')} | {ratio(wall, 'compare-6')} "
                 f"| {ratio(cpu, 'compare-4')} | {ratio(cpu, 'compare-6')} |")
lines += ["", f"load average {os.getloadavg()[0]:.1f} at the end"]
text = "\n".join(lines) + "\n"
open(os.path.join(work, "results.md"), "w").write(text)
print(text, end="")
EOF
