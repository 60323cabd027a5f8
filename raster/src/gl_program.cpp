// Compiling and linking GL programs: the renderer's and the viewer's (gl_program.h).
#include "gl_program.h"

#include <algorithm>

#include "core/error.h"

namespace gl::detail {

namespace {

// A shader's or program's info log on one line (newlines made spaces).
template <class Get> std::string oneLineLog(Get get, GLuint object) {
    std::string log(4096, '\0');
    GLsizei len = 0;
    get(object, GLsizei(log.size()), &len, log.data());
    log.resize(size_t(len));
    std::replace(log.begin(), log.end(), '\n', ' ');
    return log;
}

} // namespace

GLuint tryCompile(GLenum stage, const std::string& source, std::string& log) {
    GLuint shader = glCreateShader(stage);
    const char* text = source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok) return shader;
    log = oneLineLog(glGetShaderInfoLog, shader);
    glDeleteShader(shader);
    return 0;
}

GLuint tryLink(GLuint vertex, GLuint fragment, std::string& log) {
    GLuint program = glCreateProgram();
    glAttachShader(program, vertex);
    glAttachShader(program, fragment);
    glLinkProgram(program);
    glDeleteShader(vertex);
    glDeleteShader(fragment);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (ok) return program;
    log = oneLineLog(glGetProgramInfoLog, program);
    glDeleteProgram(program);
    return 0;
}

GLuint compileShader(GLenum stage, const std::string& source, const std::string& what) {
    std::string log;
    GLuint shader = tryCompile(stage, source, log);
    if (!shader) core::failEnvironment("the GL driver rejected " + what + ": " + log);
    return shader;
}

GLuint linkProgram(const std::string& vertex, const std::string& fragment, const std::string& what) {
    GLuint vs = compileShader(GL_VERTEX_SHADER, vertex, what);
    GLuint fs = compileShader(GL_FRAGMENT_SHADER, fragment, what);
    std::string log;
    GLuint program = tryLink(vs, fs, log);
    if (!program) core::failEnvironment("the GL driver could not link " + what + ": " + log);
    return program;
}

} // namespace gl::detail
