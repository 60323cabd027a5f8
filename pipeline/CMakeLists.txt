# pipeline: the jobs that drive both renderers and the comparator (diff, bench sweeps).
file(GLOB pipeline_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(pipeline STATIC ${pipeline_sources})
target_include_directories(pipeline PUBLIC include)
target_link_libraries(pipeline PUBLIC core raytracer raster compare PRIVATE shadediff_warnings TBB::tbb nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF)
