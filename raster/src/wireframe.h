#pragma once
// The viewer's wireframe overlay: every triangle edge of the scene drawn as a one-pixel line over
// the window, hidden where the raster's depth layer shows a nearer surface.
#include <epoxy/gl.h>

#include "core/camera.h"
#include "core/scene.h"

namespace gl::detail {

class Wireframe {
  public:
    explicit Wireframe(const core::Scene& scene); // uploads each edge once (shared edges deduplicated)
    ~Wireframe();
    Wireframe(const Wireframe&) = delete;
    Wireframe& operator=(const Wireframe&) = delete;
    // Draws the edges seen by `camera` into the bound width x height framebuffer; `normalDepth` is
    // the renderer's NormalDepth layer (view depth in w, 0 on background).
    void draw(const core::Camera& camera, GLuint normalDepth, int width, int height);

  private:
    GLuint program_ = 0, vao_ = 0, vbo_ = 0;
    GLint clipLoc_ = -1, viewLoc_ = -1;
    GLsizei vertices_ = 0;
};

} // namespace gl::detail
