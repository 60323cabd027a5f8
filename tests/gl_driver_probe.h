#pragma once
// Raw OpenGL for the tests that look at the driver itself rather than at the renderer: its limits
// and the two softpipe behaviours docs/gl-drivers.md describes, each drawn with a minimal shader.
// Only for test executables linked with libepoxy (tests/gl_drivers.cmake).
#include <epoxy/gl.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gl/context.h"
#include "gl_test_support.h"

namespace gltest {

// A context on the driver under test (SHADEDIFF_TEST_EGL_DEVICE), its GL_RENDERER checked
// against SHADEDIFF_TEST_GL_RENDERER.
struct DriverContext {
    gl::Context context{gl::Backend::Egl, envOr("SHADEDIFF_TEST_EGL_DEVICE")};
    DriverContext() {
        gl::RenderStats stats;
        stats.renderer = context.renderer();
        expectDriver(stats);
    }
};

// True on the driver where docs/gl-drivers.md measured the two behaviours the renderer works
// around: softpipe of Mesa 22.3.
inline bool isMeasuredSoftpipe(const DriverContext& dc) {
    return dc.context.renderer() == "softpipe" && dc.context.version().find("Mesa 22.3.") != std::string::npos;
}

// The most samples the renderer's framebuffer can have: min(GL_MAX_SAMPLES, GL_MAX_INTEGER_SAMPLES).
inline int maxSamples() {
    DriverContext dc;
    GLint a = 0, b = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &a);
    glGetIntegerv(GL_MAX_INTEGER_SAMPLES, &b);
    return std::min(a, b);
}

// Draws, in the current DriverContext, one triangle over a 4x4 RGBA32F target with a pass-through
// vertex stage and the fragment stage `fragment` (GLSL 330 core; writes `out vec4 o0`, may read
// `uniform bool uTwoSided`), counter-clockwise (front-facing) or clockwise. Returns o0 at pixel
// (1, 1), or (0, 0, 0, 0) where nothing was drawn; throws when a shader is rejected.
inline glm::vec4 drawProbe(const std::string& fragment, bool counterClockwise, bool twoSided) {
    auto compile = [](GLenum stage, const std::string& text) {
        GLuint sh = glCreateShader(stage);
        const char* src = text.c_str();
        glShaderSource(sh, 1, &src, nullptr);
        glCompileShader(sh);
        GLint ok = 0;
        glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
        if (!ok) {
            char log[2048] = {};
            glGetShaderInfoLog(sh, sizeof log, nullptr, log);
            throw std::runtime_error(std::string("shader rejected: ") + log);
        }
        return sh;
    };
    const std::string vertex = "#version 330 core\nlayout(location = 0) in vec2 aPosition;\n"
                               "void main() { gl_Position = vec4(aPosition, 0.0, 1.0); }\n";
    GLuint vs = compile(GL_VERTEX_SHADER, vertex), fs = compile(GL_FRAGMENT_SHADER, fragment);
    GLuint program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    glUseProgram(program);
    glUniform1i(glGetUniformLocation(program, "uTwoSided"), twoSided ? 1 : 0);

    GLuint fbo = 0, target = 0;
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenTextures(1, &target);
    glBindTexture(GL_TEXTURE_2D, target);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, 4, 4, 0, GL_RGBA, GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, target, 0);
    glViewport(0, 0, 4, 4);
    const float zero[4] = {0, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, zero);

    // One triangle covering the viewport; the clockwise one swaps two vertices.
    std::vector<float> xy = {-1, -1, 3, -1, -1, 3};
    if (!counterClockwise) xy = {-1, -1, -1, 3, 3, -1};
    GLuint vao = 0, vbo = 0;
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(xy.size() * sizeof(float)), xy.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
    glEnableVertexAttribArray(0);
    glDrawArrays(GL_TRIANGLES, 0, 3);

    std::vector<float> px(4 * 16);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, 4, 4, GL_RGBA, GL_FLOAT, px.data());
    glm::vec4 out(px[20], px[21], px[22], px[23]);
    glDeleteBuffers(1, &vbo);
    glDeleteVertexArrays(1, &vao);
    glDeleteTextures(1, &target);
    glDeleteFramebuffers(1, &fbo);
    glDeleteProgram(program);
    return out;
}

} // namespace gltest
