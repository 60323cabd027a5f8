#!/usr/bin/env bash
# Two builds of the ray caster against each other by their (c) / (b): BM_RenderOverBare of each
# build's rt_primary_bench (the render phase over the bare rtcIntersect16 loop, frame by frame, the
# median of 15 pairs), one process of each per round, the order alternating between rounds; prints
# each round and the median of the per-round ratios A / B with their spread (docs/performance.md).
#
#   bench/rt_over_bare_ab.sh A_BENCH B_BENCH [ROUNDS]     (default 6 rounds)
#
# A_BENCH, B_BENCH: rt_primary_bench binaries, say build/bench/rt_primary_bench and one built from
# an earlier commit (docs/performance.md, "Two builds"). Needs python3.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
[[ $# -ge 2 ]] || { echo "usage: rt_over_bare_ab.sh A_BENCH B_BENCH [ROUNDS]" >&2; exit 2; }
a=$1 b=$2 rounds=${3:-6}
for f in "$a" "$b"; do
    [[ -x $f ]] || { echo "rt_over_bare_ab.sh: error: $f: not an executable rt_primary_bench" >&2; exit 2; }
done
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "rt_over_bare_ab.sh: error: ROUNDS: $rounds: not a positive whole number" >&2; exit 2; }
((rounds >= 5)) || echo "rt_over_bare_ab.sh: warning: $rounds rounds: the protocol asks for at least 5" >&2
command -v python3 >/dev/null || { echo "rt_over_bare_ab.sh: error: python3: not installed" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 "$root/bench/tools/make_bench_scene.py" "$tmp" >/dev/null

# c_over_b of one process of binary $1, or a clear failure.
ratio() {
    if ! SHADEDIFF_BENCH_SCENE=$tmp/bench_scene.json "$1" --benchmark_filter='^BM_RenderOverBare' \
        --benchmark_format=json >"$tmp/out.json" 2>"$tmp/err.txt"; then
        echo "rt_over_bare_ab.sh: error: $1 failed:" >&2
        cat "$tmp/err.txt" >&2
        exit 1
    fi
    python3 - "$1" "$tmp/out.json" <<'EOF'
import json, sys
text = open(sys.argv[2]).read()  # empty when the filter matched no benchmark
runs = [b for b in json.loads(text)["benchmarks"] if b["name"].startswith("BM_RenderOverBare")] if text.strip() else []
if not runs:
    sys.exit("rt_over_bare_ab.sh: error: %s has no BM_RenderOverBare (built from an older "
             "bench/rt_primary_bench.cpp?)" % sys.argv[1])
print("%.4f" % runs[0]["c_over_b"])
EOF
}

echo "== $rounds rounds of BM_RenderOverBare, (c) / (b) of A = $a and B = $b"
results=()
for ((r = 1; r <= rounds; ++r)); do
    if ((r % 2)); then
        x=$(ratio "$a")
        y=$(ratio "$b")
    else
        y=$(ratio "$b")
        x=$(ratio "$a")
    fi
    echo "round $r: A $x  B $y"
    results+=("$x $y")
done
printf '%s\n' "${results[@]}" | python3 -c '
import statistics, sys
rows = [tuple(map(float, line.split())) for line in sys.stdin if line.strip()]
a, b = [r[0] for r in rows], [r[1] for r in rows]
q = [x / y for x, y in rows]
print("A (c)/(b): median %.3f [%.3f .. %.3f]" % (statistics.median(a), min(a), max(a)))
print("B (c)/(b): median %.3f [%.3f .. %.3f]" % (statistics.median(b), min(b), max(b)))
print("A / B, per round: median %.3f [%.3f .. %.3f] over %d rounds" % (statistics.median(q), min(q), max(q), len(q)))
'
