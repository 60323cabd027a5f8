// The viewer's HUD: text drawn on the CPU into a mask, uploaded when it changes, and copied 1:1 into
// the top-left corner of the window by a full-screen pass clipped to the box.
#include "hud.h"

#include <algorithm>

#include "core/error.h"
#include "gl_program.h"

namespace gl::detail {
namespace {

// Small enough to live beside its one user; texelFetch keeps the copy exact (no filtering).
constexpr const char* kVertex = R"(#version 330 core
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
}
)";
constexpr const char* kFragment = R"(#version 330 core
uniform sampler2D uText; // R: 1 ink, 0 box; row 0 is the box's top line
uniform ivec2 uOrigin;   // the box's bottom-left corner in window pixels
uniform ivec2 uSize;     // the box's size in pixels
out vec4 oColor;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy) - uOrigin;
    float ink = texelFetch(uText, ivec2(p.x, uSize.y - 1 - p.y), 0).r;
    oColor = vec4(vec3(ink), 1.0);
}
)";

} // namespace

Hud::Hud(TextDrawer drawText) : drawText_(std::move(drawText)) {
    SD_CHECK(drawText_ != nullptr);
    program_ = detail::linkProgram(kVertex, kFragment, "the viewer's HUD program");
    originLoc_ = glGetUniformLocation(program_, "uOrigin");
    sizeLoc_ = glGetUniformLocation(program_, "uSize");
    glUseProgram(program_);
    glUniform1i(glGetUniformLocation(program_, "uText"), 0);
    glGenTextures(1, &texture_);
    glGenVertexArrays(1, &vao_);
}

Hud::~Hud() {
    glDeleteVertexArrays(1, &vao_);
    glDeleteTextures(1, &texture_);
    glDeleteProgram(program_);
}

void Hud::draw(const std::vector<std::string>& lines, int width, int height) {
    std::vector<std::string> cut;
    size_t fit = size_t(std::max((width - 2 * kHudPad + 1) / kHudAdvance, 0));
    for (const std::string& l : lines) cut.push_back(l.substr(0, fit));
    if (cut != shown_) {
        size_t longest = 0;
        for (const std::string& l : cut) longest = std::max(longest, l.size());
        boxWidth_ = std::min(width, int(longest) * kHudAdvance - 1 + 2 * kHudPad);
        boxHeight_ = std::min(height, int(cut.size()) * kHudLine - 2 + 2 * kHudPad);
        shown_ = cut;
        if (boxWidth_ <= 0 || boxHeight_ <= 0 || longest == 0) {
            boxWidth_ = boxHeight_ = 0;
        } else {
            core::Image mask;
            mask.width = boxWidth_;
            mask.height = boxHeight_;
            mask.channels = {"R", "G", "B"};
            mask.linear = false;
            mask.pixels.assign(size_t(boxWidth_) * size_t(boxHeight_) * 3, 0.0f);
            for (size_t i = 0; i < cut.size(); ++i) drawText_(mask, kHudPad, kHudPad + int(i) * kHudLine, cut[i]);
            glBindTexture(GL_TEXTURE_2D, texture_);
            glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, boxWidth_, boxHeight_, 0, GL_RGB, GL_FLOAT, mask.pixels.data());
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
            glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        }
    }
    if (boxWidth_ == 0) return;
    // The box sits at the top-left: GL's window origin is bottom-left.
    int originY = height - boxHeight_;
    glViewport(0, originY, boxWidth_, boxHeight_);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program_);
    glUniform2i(originLoc_, 0, originY);
    glUniform2i(sizeLoc_, boxWidth_, boxHeight_);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, texture_);
    glBindVertexArray(vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glViewport(0, 0, width, height);
}

} // namespace gl::detail
