#pragma once
// A scene uploaded once to the current GL context and drawn many times (gl::render, the viewer,
// the benchmark). Needs a current gl::Context (or the viewer's window) for its whole life.
#include <cstddef>
#include <memory>
#include <vector>
#include <string>

#include "core/image.h"
#include "core/scene.h"

namespace gl {

// What changes between frames of one uploaded scene.
struct FrameParams {
    core::ShadingMode shading = core::ShadingMode::Phong; // Flat, Gouraud or Phong
    core::SpecularModel specularModel = core::SpecularModel::Phong;
    core::Camera camera;
};

// The float render targets, in attachment order (normal and depth share one RGBA32F target).
enum class Layer { Color, Ambient, Diffuse, Specular, Emission, NormalDepth, Uv, Object };

// A user's GLSL lighting function (docs/external.md): replaces our lighting in the flat and phong
// programs. `name` is the file it came from, for messages.
struct UserShader {
    std::string name;
    std::string source;
};

class SceneRenderer {
  public:
    // Uploads meshes, textures and lights, compiles the three programs and makes width x height
    // targets with `msaa` samples per pixel (1: one at the pixel centre). Throws core::Error
    // (exit 2) when the scene or size exceeds a limit of this GL implementation.
    // With `shader`, its compile and link errors are exit 2, "FILE:LINE: message".
    SceneRenderer(const core::Scene& scene, int width, int height, int msaa = 1, const UserShader* shader = nullptr);
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    // Re-makes the targets for a new size (pixels, >= 1); the uploaded scene is kept.
    void resize(int width, int height);
    // Uploads what `shading` needs beyond the common buffers (flat: its unindexed arrays), which
    // draw() otherwise does on the first frame of that mode: lets callers time it as upload.
    void prepare(core::ShadingMode shading);
    // Draws one frame into the targets (and resolves them when multisampled). Does not wait.
    void draw(const FrameParams& params);
    // Waits for the GPU (glFinish): for timing.
    static void finish();
    // Reads every layer back (float, row 0 = top) into a frame of the targets' size.
    core::Frame readback() const;
    // The GL texture name of a resolved layer, for display (the viewer samples it).
    unsigned layerTexture(Layer layer) const;
    // Reads scene.textures[index] back from GL, level by level (glGetTexImage, RGBA float): what
    // the sampler really holds, for tests. Element 0 is level 0; the rest is the mip chain.
    std::vector<core::MipLevel> readTextureLevels(size_t index) const;

    int width() const;
    int height() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gl
