#pragma once
// The viewer's comparison passes: the reference image (sRGB-encoded like display.frag's colour),
// the difference heat map |reference - raster| through a colour map, and the map's colour bar.
#include <epoxy/gl.h>

#include <functional>

#include <glm/glm.hpp>

#include "reference_worker.h"

namespace gl::detail {

// The heat map's colour for t in [0, 1] (the comparator's magma, handed in by the command line).
using ColorMap = std::function<glm::vec3(float t)>;

// The difference view's full scale: a mean absolute RGB difference of this much is the top colour.
constexpr float kDiffScale = 0.1f;
// The colour bar's width in pixels, at the window's right edge.
constexpr int kBarWidth = 8;

class ComparePass {
  public:
    explicit ComparePass(const ColorMap& colorMap);
    ~ComparePass();
    ComparePass(const ComparePass&) = delete;
    ComparePass& operator=(const ComparePass&) = delete;
    void upload(const ReferenceImage& image); // the image shown from now on
    bool hasImage() const { return width_ > 0; }
    // The reference over columns [x0, x1) of the bound width x height framebuffer.
    void drawReference(int x0, int x1, int width, int height);
    // The heat map over the whole framebuffer; `rasterColor` is the renderer's linear colour layer.
    void drawDifference(GLuint rasterColor, int width, int height);
    // The colour bar: 0 at the bottom, kDiffScale at the top.
    void drawColorBar(int width, int height);

  private:
    void pass(int kind, int x, int y, int w, int h, int width, int height);
    GLuint program_ = 0, reference_ = 0, lut_ = 0, vao_ = 0;
    GLint kindLoc_ = -1, sizeLoc_ = -1;
    int width_ = 0, height_ = 0;
};

} // namespace gl::detail
