#!/bin/bash
# The viewer's frame times without (A) and with (B) the live reference rendering, interleaved:
# 5 rounds of the same 12 orbit drags (10 frames apart) on scenes/default.json (640x480), A with no
# comparison, B in the split view (each drag makes the reference render the new view).
# Usage: bench/view_frame_times.sh [SHADEDIFF] (default build/cli/shadediff); prints each run's
# --stats line. Compare A's median with B's "while the reference renders" median, round by round.
set -euo pipefail
exe=${1:-build/cli/shadediff}
drags=""
for i in $(seq 1 12); do drags="$drags,drag 100 100 $((100 + i % 2 * 20)) 100,wait 10"; done
for r in 1 2 3 4 5; do
  for run in A B; do
    keys="wait 5$drags"
    [ "$run" = B ] && keys="C$drags"
    line=$(xvfb-run -a -s '-screen 0 1024x768x24' "$exe" view scenes/default.json --keys "$keys" --stats --no-hud 2>&1 | tail -1)
    echo "round $r $run: $line"
  done
done
