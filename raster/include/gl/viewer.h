#pragma once
// The interactive viewer (`shadediff view`): a GLFW window showing the rasterized scene, with a
// heads-up display and an optional key script.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "core/scene.h"
#include "gl/viewer_keys.h"

namespace gl {

struct ViewerOptions {
    core::ShadingMode shading = core::ShadingMode::Phong; // start mode (keys 1/2/3 switch)
    int frames = 0;                  // > 0: close after this many frames; 0: until closed (or the script ends)
    std::filesystem::path screenshot; // non-empty: the file the last frame is saved to
    std::filesystem::path shotFolder = "."; // key S saves shot-0001.png, shot-0002.png, ... here
    std::vector<KeyStep> keys;       // run one step a frame from the first frame (gl/viewer_keys.h)
    bool hud = true;                 // draw the HUD (also into screenshots)
    bool verbose = false;            // print GL_RENDERER and GL_VERSION on stderr
    bool stats = false;              // print the median frame times (with and without a reference render) at the end
    // Draws white text into an RGB image, top-left corner at (x, y): the HUD's font (raster does
    // not link the comparator, whose maps own it). Required when hud is true.
    std::function<void(core::Image& image, int x, int y, const std::string& text)> drawText;
    // The live reference (key C): renders `scene` (its camera, specular model and size) in `mode`,
    // linear, row 0 at the top; its color and specular layers are used. Called on a background
    // thread (raster does not link the ray caster). Without it key C says so in the HUD.
    std::function<core::Frame(const core::Scene& scene, core::ShadingMode mode)> renderReference;
    // The HUD's live metrics of the raster against the full reference of the same view
    // (the comparator's rmse, flip, specular loss and highlights missed; liveMetricsLine()); both frames carry their
    // color and specular layers. Called on a background thread. Without it the HUD shows no metrics.
    std::function<std::string(const core::Frame& reference, const core::Frame& raster)> liveMetrics;
    // The difference view's colour map, t in [0, 1] to display-encoded RGB (the comparator's magma).
    std::function<glm::vec3(float t)> colorMap;
};

// Opens a window of the scene's image size and runs until Esc/Q, the close button, options.frames
// or the end of options.keys (when frames is 0). Throws core::Error (exit 3) when no window can be
// opened (no display); a display lost mid-run ends the process with exit 3 (viewer_display.h). A
// key-S shot that cannot be written is reported on stderr and in the HUD and the run goes on; at
// the end (after options.screenshot is saved) core::Error counts them, with the first one's exit code. Mouse: left drag orbits the target (or moves the split divider), wheel
// zooms. Keys: 1 flat, 2 Gouraud, 3 Phong, B Phong/Blinn-Phong specular, A cycles the AOV shown,
// C cycles the comparison with the live reference (off, split, flicker, difference), E switches
// the reference between exact and the raster's mode, + and - double and halve the generated
// shapes' tessellation, H lists the keys in the HUD, S saves a
// numbered screenshot (PNG), Esc/Q quit.
void runViewer(const core::Scene& scene, const ViewerOptions& options);

// The HUD's metrics, two lines: "rmse 0.0123  flip 0.0456\nspec loss 0.789  missed 1 of 2".
std::string liveMetricsLine(double rmse, double flip, double specularLoss, int highlightsMissed, size_t highlights);

// The name of key S's n-th screenshot (n from 1): shot-0001.png, ..., shot-9999.png, shot-10000.png.
std::string screenshotName(int n);

} // namespace gl
