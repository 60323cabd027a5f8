#!/usr/bin/env bash
# What CI runs for hardening (docs/hardening.md), after the normal build and tests:
#   1. the `asan` preset (AddressSanitizer + UndefinedBehaviorSanitizer, RelWithDebInfo): build
#      everything and run the whole CTest suite under it, with the suppressions of tests/sanitizers;
#   2. the `fuzz` preset (clang-14): build the libFuzzer targets and run each for 60 s.
# Each phase prints its wall time; the script fails when a test fails or a fuzzer finds anything.
#   scripts/ci-hardening.sh [--fuzz-seconds N] [--skip-asan] [--skip-fuzz]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
fuzz_seconds=60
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
start=$(date +%s)
phase() { echo "ci-hardening: $1 took $(( $(date +%s) - $2 )) s"; }

# The sanitizer options, for the build too: gtest_discover_tests runs each test binary once after
# linking it, and an ASan binary that reports a leak there would fail the build.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$root/tests/sanitizers/ubsan.supp"
status=0

if [ $do_asan = 1 ]; then
  t=$(date +%s)
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j "$jobs"
  phase "asan build" "$t"
  t=$(date +%s)
  # The same environment as the normal test run (no DISPLAY: the tests that need one start Xvfb).
  if ! ctest --preset asan -j "$jobs"; then status=1; fi
  phase "asan tests" "$t"
fi

if [ $do_fuzz = 1 ]; then
  t=$(date +%s)
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz -j "$jobs"
  phase "fuzz build" "$t"
  t=$(date +%s)
  if ! bash scripts/fuzz.sh --no-build -t "$fuzz_seconds"; then status=1; fi
  phase "fuzzing" "$t"
fi

phase "hardening (total)" "$start"
exit $status
