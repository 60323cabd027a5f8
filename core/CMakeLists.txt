# core: scene model and loading, shapes, OBJ, textures and sampler, camera, shading model, image I/O.
# Two libraries in one folder (build/lib, installed to lib/shadediff): libshadediff_core.so,
# without OpenImageIO, and the image module libshadediff_image.so, every use of OpenImageIO, which
# core loads on the first image read or write (src/image_module.h): a process that reads no image
# never pays for loading OpenImageIO's ~250 libraries (docs/architecture.md, "Libraries").
set(core_sources
  src/camera.cpp
  src/error.cpp
  src/image.cpp
  src/image_module.cpp
  src/input_file.cpp
  src/json_reader.cpp
  src/json_text.cpp
  src/limits.cpp
  src/mesh.cpp
  src/obj.cpp
  src/output_file.cpp
  src/progress.cpp
  src/scene.cpp
  src/shading.cpp
  src/shapes.cpp
  src/texture.cpp
)
set(image_sources src/image_codec.cpp src/image_open.cpp src/texture_read.cpp)
if(NOT SHADEDIFF_FUZZ)
  add_library(shadediff_core SHARED ${core_sources})
else()
  # Fuzzing builds link the image code into core, static, so each fuzzer holds it (no module):
  # OpenImageIO then binds std::string's members to the fuzzer's instrumented copies, and the leak
  # OpenImageIO's PNG reader is known for (tests/sanitizers/lsan.supp) keeps the frames its
  # suppression names under ASan's fast unwinder (through libstdc++'s own copies it ends there).
  add_library(shadediff_core STATIC ${core_sources} ${image_sources})
  set_target_properties(shadediff_core PROPERTIES POSITION_INDEPENDENT_CODE ON) # the same objects as the shared core
  target_link_libraries(shadediff_core PRIVATE OpenImageIO::OpenImageIO)
  set_source_files_properties(src/image_module.cpp PROPERTIES COMPILE_DEFINITIONS SHADEDIFF_IMAGE_LINKED)
endif()
target_include_directories(shadediff_core PUBLIC include)
target_link_libraries(shadediff_core
  PUBLIC glm::glm
  PUBLIC nlohmann_json::nlohmann_json # core/json_text.h returns a json
  PUBLIC shadediff_sanitize # SHADEDIFF_SANITIZE reaches everything built on core
  PRIVATE shadediff_warnings tinyobjloader::tinyobjloader ${CMAKE_DL_LIBS})
# Calls inside core (shading, per pixel) bind directly, not through the PLT: nothing interposes them.
target_compile_options(shadediff_core PRIVATE -fno-semantic-interposition)
set_target_properties(shadediff_core PROPERTIES CXX_VISIBILITY_PRESET default)
if(SHADEDIFF_FUZZ)
  add_library(core INTERFACE)
  target_link_libraries(core INTERFACE shadediff_core)
  return()
endif()
target_compile_definitions(shadediff_core PRIVATE SHADEDIFF_IMAGE_MODULE="$<TARGET_FILE_NAME:shadediff_image>")

add_library(shadediff_image MODULE
  src/image_codec.cpp
  src/image_open.cpp
  src/texture_read.cpp
)
target_link_libraries(shadediff_image PRIVATE shadediff_core shadediff_warnings OpenImageIO::OpenImageIO)
set_target_properties(shadediff_core shadediff_image PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib # core loads the module from its own folder
  INSTALL_RPATH "$ORIGIN" BUILD_WITH_INSTALL_RPATH ON) # one RPATH in both trees (cli/CMakeLists.txt)
# The module exports its one entry point (shadediff_image_module) and nothing else.
set_target_properties(shadediff_image PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

# What everything else links: the shared core, and the module built whenever anything built on core is.
add_library(core INTERFACE)
target_link_libraries(core INTERFACE shadediff_core)
add_dependencies(core shadediff_image)
