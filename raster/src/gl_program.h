#pragma once
// Compiling and linking the viewer's small GL programs (raster-internal): one rule for the
// driver's refusal, exit 3 naming the program (the renderer's surface programs, which also
// report user shaders, are built in renderer.cpp).
#include <string>

#include <epoxy/gl.h>

namespace gl::detail {

// The program of `vertex` and `fragment` (complete GLSL sources, #version included); `what`
// names it in the message when the driver rejects either stage or the link.
GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& what);

} // namespace gl::detail
