#pragma once
// The interactive viewer (`shadediff view`): a GLFW window showing the rasterized scene.
#include <filesystem>

#include "core/scene.h"

namespace gl {

struct ViewerOptions {
    core::ShadingMode shading = core::ShadingMode::Phong; // start mode (keys 1/2/3 switch)
    int frames = 0;                  // > 0: close after this many frames; 0: until closed
    std::filesystem::path screenshot; // non-empty: the file the last frame (and key S) is saved to
    bool verbose = false;            // print GL_RENDERER and GL_VERSION on stderr
};

// Opens a window of the scene's image size and runs until Esc/Q, the close button or
// options.frames. Throws core::Error (exit 3) when no window can be opened (no display).
// Mouse: left drag orbits the target, wheel zooms. Keys: 1 flat, 2 Gouraud, 3 Phong,
// B Phong/Blinn-Phong specular, A cycles the AOV shown, S saves a screenshot (PNG), Esc/Q quit.
void runViewer(const core::Scene& scene, const ViewerOptions& options);

} // namespace gl
