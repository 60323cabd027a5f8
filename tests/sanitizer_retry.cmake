# The asan preset's test launcher (tests/sanitizers/retry-tracer-crash.sh, docs/hardening.md
# "Class 8"): it may run a failed test a second time only for LeakSanitizer's tracer crash. Each
# test runs a stand-in "test" that counts its runs in a file, through the launcher, and checks the
# exit status and the number of runs.
set(retry_launcher ${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/retry-tracer-crash.sh)
set(retry_work ${CMAKE_CURRENT_BINARY_DIR}/sanitizer-retry)
file(MAKE_DIRECTORY ${retry_work})
# name | what the stand-in prints on its first run (and exits 1), later runs exit `later` | want exit | want runs
foreach(spec
    "tracer_crash_is_retried|==1==Tracer caught signal 11|0|0|2"
    "fatal_error_is_retried|==1==LeakSanitizer has encountered a fatal error.|0|0|2"
    "tracer_crash_twice_fails|==1==Tracer caught signal 11|1|1|2"
    "leak_is_not_retried|ERROR: LeakSanitizer: detected memory leaks|0|1|1"
    "failed_assertion_is_not_retried|Failure: Expected equality|0|1|1")
  string(REPLACE "|" ";" parts "${spec}")
  list(GET parts 0 name)
  list(GET parts 1 first)
  list(GET parts 2 later)
  list(GET parts 3 want_exit)
  list(GET parts 4 want_runs)
  set(count ${retry_work}/${name}.runs)
  set(stand_in "n=$(cat ${count} 2>/dev/null || echo 0); echo $((n + 1)) > ${count}; if [ $n -eq 0 ]; then echo '${first}' >&2; exit 1; fi; if [ ${later} -ne 0 ]; then echo '${first}' >&2; fi; exit ${later}")
  add_test(NAME sanitizer_retry.${name}
    COMMAND bash -c "rm -f ${count}; ${retry_launcher} bash -c \"$0\"; rc=$?; runs=$(cat ${count}); echo \"exit $rc, $runs runs\"; [ $rc -eq ${want_exit} ] && [ $runs -eq ${want_runs} ]" "${stand_in}")
  set_tests_properties(sanitizer_retry.${name} PROPERTIES LABELS sanitizer TIMEOUT 30)
endforeach()
add_test(NAME sanitizer_retry.success_passes_through
  COMMAND bash -c "${retry_launcher} bash -c 'echo fine; exit 0'")
set_tests_properties(sanitizer_retry.success_passes_through PROPERTIES LABELS sanitizer TIMEOUT 30)
