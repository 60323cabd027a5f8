# pipeline: the jobs that drive both renderers and the comparator (diff, bench sweeps).
add_library(pipeline STATIC
  src/bench_folder.cpp
  src/bench_model.cpp
  src/bench_report.cpp
  src/bench_run.cpp
  src/bench_store.cpp
  src/bench_suite.cpp
  src/diff.cpp
  src/diff_report.cpp
  src/render_modes.cpp
  src/report_text.cpp
  src/scene_export.cpp
  src/scene_json.cpp
)
target_include_directories(pipeline PUBLIC include)
target_link_libraries(pipeline PUBLIC core raytracer raster compare PRIVATE shadediff_warnings shadediff_quick TBB::tbb nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF ZLIB::ZLIB)

# The reports' style sheet and inspector script (pipeline/report/) become string constants in a
# generated header, rebuilt when they change (report_text.cpp includes it).
set(report_assets ${CMAKE_CURRENT_SOURCE_DIR}/report/report.css ${CMAKE_CURRENT_SOURCE_DIR}/report/report.js)
set(report_assets_header ${CMAKE_CURRENT_BINARY_DIR}/generated/report_assets.h)
add_custom_command(OUTPUT ${report_assets_header}
  COMMAND ${CMAKE_COMMAND} -DOUT=${report_assets_header} -DCSS=${CMAKE_CURRENT_SOURCE_DIR}/report/report.css
          -DJS=${CMAKE_CURRENT_SOURCE_DIR}/report/report.js -P ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  DEPENDS ${report_assets} ${CMAKE_CURRENT_SOURCE_DIR}/report/embed.cmake
  COMMENT "Embedding the report's style sheet and inspector")
target_sources(pipeline PRIVATE ${report_assets_header})
target_include_directories(pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
