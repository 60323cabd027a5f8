#!/usr/bin/env bash
# The asan preset's test launcher (CMAKE_CROSSCOMPILING_EMULATOR, docs/hardening.md): runs one test
# command and, only when it failed with LeakSanitizer's own tracer crash, runs it once more.
# LeakSanitizer's stop-the-world tracer now and then segfaults at the exit of a process whose
# llvmpipe worker threads are still alive; it then prints one of the two lines matched below and
# the process fails without any report about our code. Every other failure (a leak, an ASan or
# UBSan report, a failed assertion, a flaky test) is returned at once, never retried.
set -u
log=$(mktemp "${TMPDIR:-/tmp}/sanitizer-retry-XXXXXX")
trap 'rm -f "$log"' EXIT
# One stream (CTest keeps both anyway); the pipeline ends only when tee has written all of it.
"$@" 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
if [ $status -ne 0 ] && grep -qE "Tracer caught signal|LeakSanitizer has encountered a fatal error" "$log"; then
  echo "retry-tracer-crash.sh: LeakSanitizer's tracer crashed (not a finding); running the test once more" >&2
  "$@"
  status=$?
fi
exit $status
