#!/usr/bin/env bash
# Where `shadediff compare` spends its time, per phase, on PNG and EXR pairs of three sizes: the
# start-up before main() (`shadediff --version` and `idiff --help`, whole process, and the dynamic
# loader's own count from LD_DEBUG=statistics), then build/bench/cmp_phases on each pair (decode,
# each metric, the rest of the report, the maps, the text output; see bench/cmp_phases.cpp).
#
#   bench/cmp_phases.sh [BUILD_DIR]          (default BUILD_DIR: build)
#
# Environment: WORK (images, default /tmp/shadediff-cmp-bench, shared with cmp_vs_idiff.sh),
# SIZES (default "640x480 1920x1080 3840x2160"), REPEATS (runs per phase, default 5), STARTS
# (start-up runs, default 10). The pairs are rendered as bench/cmp_vs_idiff.sh renders them.
set -euo pipefail

here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-build}
case $build in /*) ;; *) build=$here/$build ;; esac
shadediff=$build/cli/shadediff
phases=$build/bench/cmp_phases
work=${WORK:-/tmp/shadediff-cmp-bench}
sizes=${SIZES:-640x480 1920x1080 3840x2160}
repeats=${REPEATS:-5}
starts=${STARTS:-10}

die() { echo "cmp_phases.sh: error: $*" >&2; exit 2; }
[[ -x $shadediff && -x $phases ]] || die "build shadediff and cmp_phases first (ninja -C $build shadediff cmp_phases)"
command -v idiff >/dev/null || die "idiff not found (Debian package openimageio-tools)"
mkdir -p "$work"

echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
python3 - "$shadediff" "$starts" <<'EOF'
import os, re, statistics, subprocess, sys, time
shadediff, starts = sys.argv[1], int(sys.argv[2])
def wall(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0
def loader(cmd):
    err = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ, LD_DEBUG="statistics")).stderr
    cycles = re.search(r"total startup time in dynamic loader: (\d+) cycles", err)
    relocs = re.search(r"final number of relocations: (\d+)", err)
    return int(cycles.group(1)), int(relocs.group(1))
cmds = {"shadediff --version": [shadediff, "--version"], "idiff --help": ["idiff", "--help"]}
times = {k: [] for k in cmds}
for r in range(starts):  # alternated
    for k, c in cmds.items():
        times[k].append(wall(c))
for k, c in cmds.items():
    libs = sum(1 for line in subprocess.run(["ldd", c[0] if os.path.isabs(c[0]) else
                                             subprocess.run(["which", c[0]], capture_output=True, text=True).stdout.strip()],
                                            capture_output=True, text=True).stdout.splitlines() if "=>" in line)
    cyc, rel = loader(c)
    print(f"start-up {k:22s} wall median {1e3 * statistics.median(times[k]):7.1f} ms "
          f"(min {1e3 * min(times[k]):.1f}); {libs} libraries, {rel} symbol relocations, "
          f"loader {cyc / 1e6:.0f} M cycles")
EOF
for size in $sizes; do
  for ext in png exr; do
    for shading in phong gouraud; do
      out=$work/$shading-$size.$ext
      [[ -s $out ]] || "$shadediff" ray "$here/scenes/default.json" -o "$out" --shading "$shading" \
        --width "${size%x*}" --height "${size#*x}"
    done
    echo "== $size $ext"
    "$phases" "$work/phong-$size.$ext" "$work/gouraud-$size.$ext" "$repeats"
  done
done
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
