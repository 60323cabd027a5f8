# Unit tests: tests/<module>_*_test.cpp, one executable per file, linked against that module.
# The module is the prefix of the file name: core_, rt_, gl_, cmp_, pipe_, cli_ (cli_ tests run the real
# executable, whose path they get as SHADEDIFF_EXE).
include(GoogleTest)

set(SHADEDIFF_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(SHADEDIFF_SCENES ${PROJECT_SOURCE_DIR}/scenes)

function(shadediff_add_test file)
  get_filename_component(name ${file} NAME_WE)
  string(REGEX MATCH "^[a-z]+" prefix ${name})
  set(libs core)
  if(prefix STREQUAL "rt")
    set(libs raytracer core)
  elseif(prefix STREQUAL "gl")
    set(libs raster raytracer core)
  elseif(prefix STREQUAL "cmp")
    set(libs compare raytracer core TBB::tbb) # TBB: tests pin the thread count
  elseif(prefix STREQUAL "pipe")
    set(libs pipeline compare raster raytracer core)
  endif()
  add_executable(${name} ${file})
  target_link_libraries(${name} PRIVATE shadediff_warnings shadediff_quick ${libs} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SHADEDIFF_TEST_DATA="${SHADEDIFF_TEST_DATA}"
    SHADEDIFF_SCENES="${SHADEDIFF_SCENES}"
    SHADEDIFF_EXE="$<TARGET_FILE:shadediff>"
    SHADEDIFF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${name} shadediff)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${prefix})
endfunction()

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(f IN LISTS test_sources)
  shadediff_add_test(${f})
endforeach()

# The vector-paths test also links the comparator built for the x86-64 baseline alone, reached
# through a bridge compiled with cmp=cmp_baseline (see compare/CMakeLists.txt).
target_sources(cmp_vector_paths_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cmp_vector_paths_bridge.cpp)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cmp_vector_paths_bridge.cpp PROPERTIES
  COMPILE_DEFINITIONS cmp=cmp_baseline)
target_link_libraries(cmp_vector_paths_test PRIVATE compare_baseline)

# Extra CTest scripts (end-to-end, bad-input suite, ...) registered by each module.
file(GLOB test_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f IN LISTS test_scripts)
  include(${f})
endforeach()
if(SHADEDIFF_BUILD_PYTHON)
  add_subdirectory(python) # pytest of the Python module and its examples (docs/python.md)
endif()

# The watertightness test splits coverage with the comparator's cmp::splitCoverage.
target_link_libraries(gl_watertight_test PRIVATE compare)
target_link_libraries(gl_view_test PRIVATE compare) # the HUD font, to check its text by pixels

# The export test reads glTF back with tinygltf (docs/external.md).
target_link_libraries(pipe_scene_export_test PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)

# The missing-image-module test copies libshadediff_core.so alone into a folder of its own.
target_compile_definitions(rt_cli_test PRIVATE SHADEDIFF_CORE_LIBRARY="$<TARGET_FILE:shadediff_core>")
