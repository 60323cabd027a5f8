// Compiling and linking GL programs: the renderer's and the viewer's (gl_program.h).
#include "gl_program.h"

#include <algorithm>

#include "core/error.h"

namespace gl::detail {

namespace {

// `object` when GL's `status` on it holds; else 0, with its info log on one line (newlines made
// spaces) in `log` and the object deleted. A shader and a program are checked alike, through
// parallel calls: glGetShaderiv, glGetShaderInfoLog, glDeleteShader and their glGetProgram twins.
template <class Query, class GetLog, class Delete>
GLuint keepIfOk(GLuint object, GLenum status, Query query, GetLog getLog, Delete del, std::string& log) {
    GLint ok = 0;
    query(object, status, &ok);
    if (ok) return object;
    log.assign(4096, '\0');
    GLsizei len = 0;
    getLog(object, GLsizei(log.size()), &len, log.data());
    log.resize(size_t(len));
    std::replace(log.begin(), log.end(), '\n', ' ');
    del(object);
    return 0;
}

} // namespace

GLuint tryCompile(GLenum stage, const std::string& source, std::string& log) {
    GLuint shader = glCreateShader(stage);
    const char* text = source.c_str();
    glShaderSource(shader, 1, &text, nullptr);
    glCompileShader(shader);
    return keepIfOk(shader, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog, glDeleteShader, log);
}

GLuint tryLink(GLuint vertex, GLuint fragment, std::string& log) {
    GLuint program = glCreateProgram();
    glAttachShader(program, vertex);
    glAttachShader(program, fragment);
    glLinkProgram(program);
    glDeleteShader(vertex);
    glDeleteShader(fragment);
    return keepIfOk(program, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog, glDeleteProgram, log);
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
