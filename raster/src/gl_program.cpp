// Compiling and linking the viewer's small GL programs (gl_program.h).
#include "gl_program.h"

#include <algorithm>

#include "core/error.h"

namespace gl::detail {

GLuint tryCompile(GLenum stage, const std::string& source, std::string& log) {
    GLuint shader = glCreateShader(stage);
    const char* text = source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (ok) return shader;
    log.assign(4096, '\0');
    GLsizei len = 0;
    glGetShaderInfoLog(shader, GLsizei(log.size()), &len, log.data());
    log.resize(size_t(len));
    std::replace(log.begin(), log.end(), '\n', ' ');
    glDeleteShader(shader);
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
