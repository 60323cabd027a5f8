# compare: metrics (mae, rmse, psnr, max_abs, ssim, flip), masks, highlight analysis, maps, reports.
# No Embree, no GL: it only needs core's images.
add_library(compare STATIC
  src/analysis.cpp
  src/batch.cpp
  src/compare.cpp
  src/condition.cpp
  src/flip.cpp
  src/hdr_flip.cpp
  src/junit.cpp
  src/maps.cpp
  src/metrics.cpp
  src/ssim.cpp
)
target_include_directories(compare PUBLIC include)
target_link_libraries(compare PUBLIC core PRIVATE shadediff_warnings TBB::tbb nlohmann_json::nlohmann_json)
# flip.cpp and ssim.cpp promise the same bits on every x86-64 CPU, whichever of their AVX-512, AVX2
# and SSE2 clones runs: no floating-point contraction (a fused multiply-add rounds once where the other
# path rounds twice), and no errno from sqrt, so a lane-by-lane square root vectorizes. Their
# generic vectors pass between functions inlined into one another; GCC's -Wpsabi note (AVX-sized
# vectors without AVX change the calling convention; Clang says the same) concerns calls that never
# happen there.
set(shadediff_exact_vector_options -ffp-contract=off -fno-math-errno -Wno-psabi)
set_source_files_properties(src/flip.cpp src/ssim.cpp PROPERTIES COMPILE_OPTIONS "${shadediff_exact_vector_options}")

# The same three files built for the x86-64 baseline alone, in their own namespace (cmp_baseline),
# so that tests/cmp_vector_paths_test.cpp can hold the SSE2 results against the clone the CPU
# picks (AVX-512 or AVX2) in one process.
add_library(compare_baseline STATIC EXCLUDE_FROM_ALL src/flip.cpp src/metrics.cpp src/ssim.cpp)
target_include_directories(compare_baseline PUBLIC include)
target_compile_definitions(compare_baseline PRIVATE SHADEDIFF_NO_VECTOR_CLONES cmp=cmp_baseline)
target_link_libraries(compare_baseline PUBLIC core PRIVATE shadediff_warnings TBB::tbb)
