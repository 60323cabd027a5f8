#pragma once
// The GLSL files of raster/src/shaders, embedded at build time (raster/cmake/embed_shaders.cmake).
#include <string_view>

namespace gl::detail {

// The text of shader file `name` ("surface.frag"), or an empty view when there is none.
std::string_view shaderSource(std::string_view name);

} // namespace gl::detail
