#pragma once
// The viewer's mesh overlays: every triangle edge of the scene as a one-pixel line, and every
// vertex as a 3-pixel dot coloured by the specular term Gouraud shading computes there (where the
// highlight is sampled), both hidden where the raster's depth layer shows a nearer surface.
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
    // Computes the dots' colours for this camera, the scene's lights and materials and `model`
    // (display-encoded specular of core::shade at each vertex with its vertex normal).
    void setDots(const core::Scene& scene, const core::Camera& camera, core::SpecularModel model);
    // Draws the edges and/or the dots seen by `camera` into the bound width x height framebuffer;
    // `normalDepth` is the renderer's NormalDepth layer (view depth in w, 0 on background).
    void draw(const core::Camera& camera, GLuint normalDepth, int width, int height, bool lines, bool dots);

  private:
    GLuint program_ = 0, vao_ = 0, vbo_ = 0;
    GLint clipLoc_ = -1, viewLoc_ = -1;
    GLsizei vertices_ = 0;
    GLuint dotVao_ = 0, dotVbo_ = 0;
    GLsizei dots_ = 0;
};

} // namespace gl::detail
