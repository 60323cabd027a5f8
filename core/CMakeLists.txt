# core: scene model and loading, shapes, OBJ, textures and sampler, camera, shading model, image I/O.
add_library(core STATIC
  src/camera.cpp
  src/error.cpp
  src/image.cpp
  src/image_open.cpp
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
target_include_directories(core PUBLIC include)
target_link_libraries(core
  PUBLIC glm::glm
  PUBLIC nlohmann_json::nlohmann_json # core/json_text.h returns a json
  PUBLIC shadediff_sanitize # SHADEDIFF_SANITIZE reaches everything built on core
  PRIVATE shadediff_warnings tinyobjloader::tinyobjloader
          OpenImageIO::OpenImageIO)
