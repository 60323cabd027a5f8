# The physics of `shadediff bench --quick` (tests/pipe_bench_physics.cpp): one CTest test, so that
# the quick suite runs once (in the fixture's SetUpTestSuite) for all its cases rather than once per
# discovered case. Its results stay in tests/bench-quick of the build folder for a look afterwards.
add_executable(pipe_bench_physics ${CMAKE_CURRENT_SOURCE_DIR}/pipe_bench_physics.cpp)
target_link_libraries(pipe_bench_physics PRIVATE shadediff_warnings pipeline compare raster raytracer core
                      GTest::gtest_main)
target_compile_definitions(pipe_bench_physics PRIVATE
  SHADEDIFF_EXE="$<TARGET_FILE:shadediff>"
  SHADEDIFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SHADEDIFF_BENCH_QUICK_OUT="${CMAKE_CURRENT_BINARY_DIR}/bench-quick")
add_dependencies(pipe_bench_physics shadediff)
add_test(NAME pipe_bench_physics COMMAND pipe_bench_physics)
set_tests_properties(pipe_bench_physics PROPERTIES LABELS pipe TIMEOUT 600)
