# libFuzzer targets for everything shadediff reads from files people hand it: scene JSON (with the
# files it names), OBJ/MTL, images for `compare`, the bench suite, job files and manifest. Built by
# the `fuzz` preset (clang-14), where SHADEDIFF_SANITIZE adds fuzzer-no-link so the libraries carry
# coverage instrumentation; run them with scripts/fuzz.sh (docs/hardening.md).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SHADEDIFF_FUZZ needs clang (libFuzzer); use the 'fuzz' preset (clang++-14)")
endif()

function(shadediff_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE shadediff_warnings core)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

shadediff_add_fuzzer(fuzz_scene)
target_link_libraries(fuzz_scene PRIVATE nlohmann_json::nlohmann_json)
shadediff_add_fuzzer(fuzz_obj)
shadediff_add_fuzzer(fuzz_image)
# The bench readers without the renderers: the suite reader and the stored-results readers are
# compiled in, so no GL or Embree library is built for fuzzing.
shadediff_add_fuzzer(fuzz_bench)
target_sources(fuzz_bench PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src/bench_suite.cpp
                                  ${PROJECT_SOURCE_DIR}/pipeline/src/bench_store.cpp)
target_include_directories(fuzz_bench PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/include)
target_link_libraries(fuzz_bench PRIVATE nlohmann_json::nlohmann_json)
