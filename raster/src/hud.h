#pragma once
// The viewer's heads-up display: lines of text in an opaque box at the window's top-left corner,
// drawn over the current framebuffer (so screenshots show it).
#include <epoxy/gl.h>

#include <functional>
#include <string>
#include <vector>

#include "core/image.h"

namespace gl::detail {

// Draws `text` in white into an RGB image with its top-left corner at pixel (x, y) (the 5x7 font of
// the comparator's maps, 6 pixels a character, handed in by the command line).
using TextDrawer = std::function<void(core::Image& image, int x, int y, const std::string& text)>;

// The box's layout, in window pixels: kHudPad of black around the text, kHudLine pixels a line.
constexpr int kHudPad = 3, kHudLine = 9, kHudAdvance = 6;

class Hud {
  public:
    explicit Hud(TextDrawer drawText);
    ~Hud();
    Hud(const Hud&) = delete;
    Hud& operator=(const Hud&) = delete;
    // Draws `lines` (cut to the window's width) into the bound framebuffer of width x height.
    void draw(const std::vector<std::string>& lines, int width, int height);

  private:
    TextDrawer drawText_;
    GLuint program_ = 0, texture_ = 0, vao_ = 0;
    GLint originLoc_ = -1, sizeLoc_ = -1;
    std::vector<std::string> shown_; // the lines in texture_
    int boxWidth_ = 0, boxHeight_ = 0;
};

} // namespace gl::detail
