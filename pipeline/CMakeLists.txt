# pipeline: the jobs that drive both renderers and the comparator (diff, bench sweeps).
add_library(pipeline STATIC
  src/bench_report.cpp
  src/bench_run.cpp
  src/bench_store.cpp
  src/bench_suite.cpp
  src/diff.cpp
  src/diff_report.cpp
  src/scene_export.cpp
  src/scene_json.cpp
)
target_include_directories(pipeline PUBLIC include)
target_link_libraries(pipeline PUBLIC core raytracer raster compare PRIVATE shadediff_warnings TBB::tbb nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF)
