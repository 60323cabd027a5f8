# Performance benchmarks (Google Benchmark): bench/<module>_*_bench.cpp, one executable each,
# linked like the tests. Whole-process comparisons against other tools are shell harnesses
# (bench/*.sh) documented in docs/performance.md. Never timing assertions inside tests.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(file IN LISTS bench_sources)
  get_filename_component(name ${file} NAME_WE)
  string(REGEX MATCH "^[a-z]+" prefix ${name})
  set(libs core)
  if(prefix STREQUAL "rt")
    set(libs raytracer core embree TBB::tbb)
  elseif(prefix STREQUAL "gl")
    set(libs raster raytracer core)
  elseif(prefix STREQUAL "cmp")
    set(libs compare core)
  endif()
  add_executable(${name} ${file})
  target_link_libraries(${name} PRIVATE shadediff_warnings ${libs} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SHADEDIFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# compare's phases on two files, in one process (bench/cmp_phases.sh; docs/performance.md).
# With the executable's allocator (cli/large_pages.cpp), so that its memory behaves as compare's.
add_executable(cmp_phases cmp_phases.cpp ${PROJECT_SOURCE_DIR}/cli/large_pages.cpp)
target_link_libraries(cmp_phases PRIVATE shadediff_warnings compare core)
