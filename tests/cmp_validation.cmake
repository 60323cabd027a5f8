# Validation of the comparator against independent implementations (run by CTest, label "cmp"):
# ssim against scikit-image, mae/rmse/psnr against numpy, flip against known answers and a 2-D
# numpy FLIP, and the diff report opened in headless Chromium. Debian's /usr/bin/python3 has
# numpy, scipy, scikit-image, PIL and tifffile (python3-skimage); chromium and openimageio-tools
# (oiiotool) are Debian packages too.
set(SHADEDIFF_SYSTEM_PYTHON /usr/bin/python3)
add_test(NAME cmp_validation_metrics
  COMMAND ${SHADEDIFF_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_metrics.py
          --shadediff $<TARGET_FILE:shadediff> --workdir ${CMAKE_CURRENT_BINARY_DIR}/validation/metrics)
add_test(NAME cmp_validation_report_chromium
  COMMAND ${SHADEDIFF_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_report.py
          --shadediff $<TARGET_FILE:shadediff> --workdir ${CMAKE_CURRENT_BINARY_DIR}/validation/report)
set_tests_properties(cmp_validation_metrics cmp_validation_report_chromium PROPERTIES LABELS cmp TIMEOUT 300)
# The quantities conditions read (p99, p999, over(T), the largest error) against numpy, and hdr_flip
# against NVIDIA's FLIP tool's known answers (tests/data/hdr-flip).
add_test(NAME cmp_validation_conditions
  COMMAND ${SHADEDIFF_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/validate_conditions.py
          --shadediff $<TARGET_FILE:shadediff> --data ${CMAKE_CURRENT_SOURCE_DIR}/data/hdr-flip
          --workdir ${CMAKE_CURRENT_BINARY_DIR}/validation/conditions)
set_tests_properties(cmp_validation_conditions PROPERTIES LABELS cmp TIMEOUT 300)
