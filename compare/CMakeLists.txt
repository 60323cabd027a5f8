# compare: metrics (mae, rmse, psnr, max_abs, ssim, flip), masks, highlight analysis, maps, reports.
# No Embree, no GL: it only needs core's images.
add_library(compare STATIC
  src/analysis.cpp
  src/compare.cpp
  src/flip.cpp
  src/maps.cpp
  src/metrics.cpp
  src/ssim.cpp
)
target_include_directories(compare PUBLIC include)
target_link_libraries(compare PUBLIC core PRIVATE shadediff_warnings TBB::tbb nlohmann_json::nlohmann_json)
# flip.cpp's colour loop passes generic vectors between lambdas inlined into one function; GCC's
# -Wpsabi note (AVX-sized vectors without AVX change the calling convention) concerns calls that
# never happen there.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/flip.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)
endif()
