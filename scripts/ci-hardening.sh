#!/usr/bin/env bash
# What CI runs for hardening (docs/hardening.md), after the normal build and tests:
#   1. the `asan` preset (AddressSanitizer + UndefinedBehaviorSanitizer, RelWithDebInfo): build
#      everything and run the whole CTest suite under it, with the suppressions of tests/sanitizers;
#   2. the `fuzz` preset (clang-14): build the libFuzzer targets and run each on a fixed number of
#      inputs from a fixed seed (scripts/fuzz.sh --ci: the same inputs on every run).
# Each phase prints its wall time; the script fails when a test fails or a fuzzer finds anything.
#   scripts/ci-hardening.sh [--fuzz-seconds N] [--skip-asan] [--skip-fuzz]
# --fuzz-seconds N: fuzz for N seconds per target instead (exploring: different inputs each run).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
fuzz_seconds=
do_asan=1
do_fuzz=1
while [ $# -gt 0 ]; do
  case "$1" in
    --fuzz-seconds) fuzz_seconds=$2; shift 2 ;;
    --skip-asan) do_asan=0; shift ;;
    --skip-fuzz) do_fuzz=0; shift ;;
    *) echo "ci-hardening.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
jobs=$(nproc)
# CPU seconds (user + sys) of the commands this script has run and waited for (/proc/PID/stat
# fields 16 and 17, cutime and cstime, in clock ticks).
ticks=$(getconf CLK_TCK)
cpu() { awk -v t="$ticks" '{ printf "%d", ($16 + $17) / t }' /proc/$$/stat; }
start=$(date +%s)
start_cpu=$(cpu)
# Each phase prints its wall time and the CPU time it used: on a machine shared with other work the
# wall time is inflated, and CPU / cores is the estimate of the wall time on an idle machine.
phase() { # name start-seconds start-cpu
  echo "ci-hardening: $1 took $(( $(date +%s) - $2 )) s wall, $(( $(cpu) - $3 )) s CPU ($jobs cores, load $(cut -d' ' -f1 /proc/loadavg))"
}
build_preset() { # name: configure and build that preset, timed
  local t c
  t=$(date +%s); c=$(cpu)
  cmake --preset "$1" >/dev/null
  cmake --build --preset "$1" -j "$jobs"
  phase "$1 build" "$t" "$c"
}

# The sanitizer options, for the build too: gtest_discover_tests runs each test binary once after
# linking it, and an ASan binary that reports a leak there would fail the build.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:intercept_tls_get_addr=0"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/sanitizers/ubsan.supp"
status=0

if [ $do_asan = 1 ]; then
  build_preset asan
  t=$(date +%s); c=$(cpu)
  # The same environment as the normal test run (no DISPLAY: the tests that need one start Xvfb).
  if ! ctest --preset asan -j "$jobs"; then status=1; fi
  phase "asan tests" "$t" "$c"
fi

if [ $do_fuzz = 1 ]; then
  build_preset fuzz
  t=$(date +%s); c=$(cpu)
  fuzz_budget=(--ci)
  [ -z "$fuzz_seconds" ] || fuzz_budget=(-t "$fuzz_seconds")
  if ! bash scripts/fuzz.sh --no-build "${fuzz_budget[@]}"; then status=1; fi
  phase "fuzzing" "$t" "$c"
fi

phase "hardening (total)" "$start" "$start_cpu"
exit $status
