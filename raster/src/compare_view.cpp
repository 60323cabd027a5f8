// The comparison passes of the viewer: one full-screen triangle whose fragment shader shows the
// reference, the difference or the colour bar, clipped to its region by the viewport and scissor.
#include "compare_view.h"

#include <vector>

#include "core/error.h"
#include "gl_program.h"

namespace gl::detail {
namespace {

constexpr const char* kVertex = R"(#version 330 core
out vec2 vScreen; // [0, 1]^2 over the framebuffer, (0, 0) bottom-left
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vScreen = p;
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
)";
// Kind 0: the reference; 1: the difference heat map; 2: the colour bar. Screen coordinates come
// from gl_FragCoord so that a viewport smaller than the window still samples the right texel.
constexpr const char* kFragment = R"(#version 330 core
uniform sampler2D uReference; // linear RGB, row 0 at the top of the image
uniform sampler2D uRaster;    // the renderer's linear colour layer, row 0 at the bottom
uniform sampler2D uLut;       // 256 x 1 colour map, display-encoded
uniform int uKind;
uniform vec2 uSize;           // the framebuffer's size in pixels
uniform float uScale;         // the difference shown as the top colour
out vec4 oColor;
float encodeSrgb(float v) {
    v = clamp(v, 0.0, 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}
vec3 lut(float t) { return texture(uLut, vec2((clamp(t, 0.0, 1.0) * 255.0 + 0.5) / 256.0, 0.5)).rgb; }
void main() {
    vec2 s = gl_FragCoord.xy / uSize;
    vec3 ref = texture(uReference, vec2(s.x, 1.0 - s.y)).rgb;
    if (uKind == 0) {
        oColor = vec4(encodeSrgb(ref.r), encodeSrgb(ref.g), encodeSrgb(ref.b), 1.0);
    } else if (uKind == 1) {
        vec3 d = abs(ref - texture(uRaster, s).rgb);
        oColor = vec4(lut((d.r + d.g + d.b) / 3.0 / uScale), 1.0);
    } else {
        oColor = vec4(lut(s.y), 1.0);
    }
}
)";

void nearest(GLuint texture) {
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

} // namespace

ComparePass::ComparePass(const ColorMap& colorMap) {
    SD_CHECK(colorMap != nullptr);
    program_ = detail::linkProgram(kVertex, kFragment, "the viewer's comparison program");
    glUseProgram(program_);
    glUniform1i(glGetUniformLocation(program_, "uReference"), 0);
    glUniform1i(glGetUniformLocation(program_, "uRaster"), 1);
    glUniform1i(glGetUniformLocation(program_, "uLut"), 2);
    glUniform1f(glGetUniformLocation(program_, "uScale"), kDiffScale);
    kindLoc_ = glGetUniformLocation(program_, "uKind");
    sizeLoc_ = glGetUniformLocation(program_, "uSize");
    std::vector<float> lut(256 * 3);
    for (int i = 0; i < 256; ++i) {
        glm::vec3 c = colorMap(float(i) / 255.0f);
        for (int k = 0; k < 3; ++k) lut[size_t(i) * 3 + size_t(k)] = c[k];
    }
    glGenTextures(1, &lut_);
    nearest(lut_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, 256, 1, 0, GL_RGB, GL_FLOAT, lut.data());
    glGenTextures(1, &reference_);
    nearest(reference_);
    glGenVertexArrays(1, &vao_);
}

ComparePass::~ComparePass() {
    glDeleteVertexArrays(1, &vao_);
    glDeleteTextures(1, &reference_);
    glDeleteTextures(1, &lut_);
    glDeleteProgram(program_);
}

void ComparePass::upload(const ReferenceImage& image) {
    SD_CHECK(image.color.size() == size_t(image.width) * size_t(image.height));
    glBindTexture(GL_TEXTURE_2D, reference_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, image.width, image.height, 0, GL_RGBA, GL_FLOAT, image.color.data());
    width_ = image.width;
    height_ = image.height;
}

void ComparePass::pass(int kind, int x, int y, int w, int h, int width, int height) {
    if (w <= 0 || h <= 0) return;
    glViewport(x, y, w, h);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program_);
    glUniform1i(kindLoc_, kind);
    glUniform2f(sizeLoc_, float(width), float(height));
    glBindVertexArray(vao_);
    // The triangle covers the viewport; vScreen is unused: the shader works from gl_FragCoord.
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glViewport(0, 0, width, height);
}

void ComparePass::drawReference(int x0, int x1, int width, int height) {
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, reference_);
    pass(0, x0, 0, x1 - x0, height, width, height);
}

void ComparePass::drawDifference(GLuint rasterColor, int width, int height) {
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, reference_);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, rasterColor);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, lut_);
    glActiveTexture(GL_TEXTURE0);
    pass(1, 0, 0, width, height, width, height);
}

void ComparePass::drawColorBar(int width, int height) {
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, lut_);
    glActiveTexture(GL_TEXTURE0);
    pass(2, width - kBarWidth, 0, kBarWidth, height, width, height);
}

} // namespace gl::detail
