#!/usr/bin/env bash
# Whole-process speed of `shadediff compare` against OpenImageIO's `idiff` on the same 1920x1080
# pair, timed in one hyperfine run per format so the ratios share the machine's state.
#
#   bench/cmp_vs_idiff.sh [BUILD_DIR]        (default BUILD_DIR: build)
#
# Environment: WORK (folder for the images and results, default /tmp/shadediff-cmp-bench),
# ROUNDS (default 3), RUNS (timed runs per command per round, default 4), WARMUP (default 1),
# FORMATS (default "png exr"). hyperfine times one command's runs back to back; on a shared
# machine the load drifts, so the three commands are timed in several rounds and the figures are
# the medians over every run of every round.
#
# The pair: scenes/default.json ray cast at 1920x1080 with --shading phong (reference) and
# --shading gouraud (test), once as 8-bit sRGB PNG (RGB) and once as EXR (float, every AOV as a
# layer: 23 channels). Rendered once into WORK and reused (delete WORK to render again).
#
# Timed, per format:
#   idiff -fail 1 -warn 1 A B                                  (thresholds of 1 so it exits 0; the
#                                                               work is the same at any threshold)
#   shadediff compare A B --metric mae,rmse,psnr,max_abs       ("compare-4")
#   shadediff compare A B                                      ("compare-6": all six metrics; on the
#                                                               EXR pair also the specular and
#                                                               diffuse highlight analyses)
# Targets (issue 5): compare-4 no slower than idiff; compare-6 within 1.5x idiff's time.
# Prints a table with the mean wall times, the ratios to idiff and whether each target is met (and
# the CPU times, user + system over every thread, with their ratios), and
# writes it to WORK/results.md with hyperfine's JSON beside it (WORK/hyperfine-<format>-<round>.json).
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$here/$build ;; esac
shadediff=$build/cli/shadediff
work=${WORK:-/tmp/shadediff-cmp-bench}
rounds=${ROUNDS:-3}
runs=${RUNS:-4}
warmup=${WARMUP:-1}
formats=${FORMATS:-png exr}

die() { echo "cmp_vs_idiff.sh: error: $*" >&2; exit 2; }
[[ -x $shadediff ]] || die "$shadediff: not built (ninja -C $build shadediff)"
command -v idiff >/dev/null || die "idiff not found (Debian package openimageio-tools)"
command -v hyperfine >/dev/null || die "hyperfine not found (Debian package hyperfine)"
command -v python3 >/dev/null || die "python3 not found"
mkdir -p "$work"

# Render the pair (the ray caster needs no GPU and no display).
for shading in phong gouraud; do
  for ext in $formats; do
    out=$work/$shading.$ext
    if [[ ! -s $out ]]; then
      "$shadediff" ray "$here/scenes/default.json" -o "$out" --shading "$shading" --width 1920 --height 1080
    fi
  done
done

for ext in $formats; do
  a=$work/phong.$ext
  b=$work/gouraud.$ext
  for round in $(seq "$rounds"); do
    hyperfine --warmup "$warmup" --runs "$runs" --shell=none --style basic \
      --export-json "$work/hyperfine-$ext-$round.json" \
      -n "idiff" "idiff -fail 1 -warn 1 $a $b" \
      -n "compare-4" "$shadediff compare $a $b --metric mae,rmse,psnr,max_abs" \
      -n "compare-6" "$shadediff compare $a $b"
  done
done

python3 - "$work" "$rounds" $formats <<'EOF'
import json, os, platform, statistics, sys
work, rounds, formats = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
lines = [f"machine: {os.cpu_count()} logical cores, {platform.processor() or platform.machine()}, "
         f"load average {os.getloadavg()[0]:.1f} at the end", "",
         f"medians over {rounds} rounds; ± half the interquartile range", "",
         "| pair | idiff (s) | compare-4 (s) | compare-6 (s) | compare-4 / idiff (target <= 1) "
         "| compare-6 / idiff (target <= 1.5) |",
         "|---|---|---|---|---|---|"]
for ext in formats:
    names = ("idiff", "compare-4", "compare-6")
    times = {k: [] for k in names}
    cpu = {k: [] for k in names}
    for round in range(1, rounds + 1):
        for r in json.load(open(os.path.join(work, f"hyperfine-{ext}-{round}.json")))["results"]:
            times[r["command"]] += r["times"]
            cpu[r["command"]].append(r["user"] + r["system"])  # hyperfine gives the round's mean
    # wall: median and half the interquartile range over every run of every round; CPU: the
    # median of the rounds' means
    t = {k: (statistics.median(v), (statistics.quantiles(v, n=4)[2] - statistics.quantiles(v, n=4)[0]) / 2 if len(v) > 1 else 0.0)
         for k, v in times.items()}
    cpu = {k: statistics.median(v) for k, v in cpu.items()}
    r4, r6 = t["compare-4"][0] / t["idiff"][0], t["compare-6"][0] / t["idiff"][0]
    cell = lambda k: f"{t[k][0]:.3f} ± {t[k][1]:.3f}"
    lines.append(f"| 1920x1080 {ext}, wall | {cell('idiff')} | {cell('compare-4')} | {cell('compare-6')} "
                 f"| {r4:.2f} ({'met' if r4 <= 1 else 'missed'}) | {r6:.2f} ({'met' if r6 <= 1.5 else 'missed'}) |")
    # CPU time (user + system over all threads) says how much work each does, which stays
    # comparable when other jobs share the cores; the targets are on wall time.
    c4, c6 = cpu["compare-4"] / cpu["idiff"], cpu["compare-6"] / cpu["idiff"]
    lines.append(f"| 1920x1080 {ext}, CPU | {cpu['idiff']:.3f} | {cpu['compare-4']:.3f} | {cpu['compare-6']:.3f} "
                 f"| {c4:.2f} | {c6:.2f} |")
text = "\n".join(lines) + "\n"
open(os.path.join(work, "results.md"), "w").write(text)
print(text, end="")
EOF
