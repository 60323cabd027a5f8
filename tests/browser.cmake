# The reports in a real browser (label "browser"): Debian's chromium headless through
# chromium-driver and python3-selenium, on a diff report and a two-job bench report made here; screenshots stay in
# the build tree (tests/browser-artifacts/screenshots). Needs the Python module to read the EXRs.
if(SHADEDIFF_BUILD_PYTHON)
  add_test(NAME browser_report
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser/report_browser_test.py
            $<TARGET_FILE:shadediff> ${PROJECT_SOURCE_DIR}/scenes ${CMAKE_CURRENT_BINARY_DIR}/browser-artifacts)
  set_tests_properties(browser_report PROPERTIES LABELS browser TIMEOUT 180
    ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:shadediff_python>")
endif()
