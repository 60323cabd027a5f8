// Compiling and linking the viewer's small GL programs (gl_program.h).
#include "gl_program.h"

#include "core/error.h"

namespace gl::detail {

namespace {

GLuint compileStage(GLenum stage, const std::string& source, const std::string& what) {
    GLuint sh = glCreateShader(stage);
    const char* src = source.c_str();
    glShaderSource(sh, 1, &src, nullptr);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        glGetShaderInfoLog(sh, sizeof log, nullptr, log);
        glDeleteShader(sh);
        core::failEnvironment("the GL driver rejected " + what + ": " + log);
    }
    return sh;
}

} // namespace

GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& what) {
    GLuint vs = compileStage(GL_VERTEX_SHADER, vertex, what);
    GLuint fs = compileStage(GL_FRAGMENT_SHADER, fragment, what);
    GLuint program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        glDeleteProgram(program);
        core::failEnvironment("the GL driver could not link " + what);
    }
    return program;
}

} // namespace gl::detail
