#pragma once
// Compiling GL shaders and linking programs (raster-internal): one rule for the driver's refusal,
// its log on one line and exit 3 naming what was built (the renderer's surface programs, which
// also report user shaders, compile and link through tryCompile and tryLink).
#include <string>

#include <epoxy/gl.h>

namespace gl::detail {

// The compiled shader, or 0 with the driver's log in `log` (newlines made spaces: one line).
GLuint tryCompile(GLenum stage, const std::string& source, std::string& log);

// The program linked from two compiled shaders (deleted here either way), or 0 with the driver's
// log in `log` (one line).
GLuint tryLink(GLuint vertex, GLuint fragment, std::string& log);

// The compiled shader; exit 3 naming `what` when the driver rejects it.
GLuint compileShader(GLenum stage, const std::string& source, const std::string& what);

// The program of `vertex` and `fragment` (complete GLSL sources, #version included); `what`
// names it in the message when the driver rejects either stage or the link.
GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& what);

} // namespace gl::detail
