#!/usr/bin/env bash
# Whole-process speed of `shadediff compare` against OpenImageIO's `idiff` on the same 1920x1080
# pair, timed in one hyperfine run per format so the ratios share the machine's state.
#
#   bench/cmp_vs_idiff.sh [BUILD_DIR]        (default BUILD_DIR: build)
#
# Environment: WORK (folder for the images and results, default /tmp/shadediff-cmp-bench),
# RUNS (timed runs per command, default 10), WARMUP (default 2), FORMATS (default "png exr").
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
# writes it to WORK/results.md with hyperfine's JSON beside it (WORK/hyperfine-<format>.json).
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$here/$build ;; esac
shadediff=$build/cli/shadediff
work=${WORK:-/tmp/shadediff-cmp-bench}
runs=${RUNS:-10}
warmup=${WARMUP:-2}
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
  hyperfine --warmup "$warmup" --runs "$runs" --shell=none --style basic \
    --export-json "$work/hyperfine-$ext.json" \
    -n "idiff" "idiff -fail 1 -warn 1 $a $b" \
    -n "compare-4" "$shadediff compare $a $b --metric mae,rmse,psnr,max_abs" \
    -n "compare-6" "$shadediff compare $a $b"
done

python3 - "$work" $formats <<'EOF'
import json, os, platform, sys
work, formats = sys.argv[1], sys.argv[2:]
lines = [f"machine: {os.cpu_count()} logical cores, {platform.processor() or platform.machine()}, "
         f"load average {os.getloadavg()[0]:.1f} at the end", "",
         "| pair | idiff (s) | compare-4 (s) | compare-6 (s) | compare-4 / idiff (target <= 1) "
         "| compare-6 / idiff (target <= 1.5) |",
         "|---|---|---|---|---|---|"]
for ext in formats:
    res = {r["command"]: r for r in json.load(open(os.path.join(work, f"hyperfine-{ext}.json")))["results"]}
    t = {k: (res[k]["mean"], res[k]["stddev"] or 0.0) for k in ("idiff", "compare-4", "compare-6")}
    cpu = {k: res[k]["user"] + res[k]["system"] for k in t}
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
