#pragma once
// The render-modes-and-compare core that `diff` and `bench` share: the ray-traced reference
// (`exact`), the ray caster's `phong` on the same mesh, the shading modes by the rasterizer (or the
// ray caster's twins when no GL context can be made), one name for each, and every test compared
// against both references with one set of compare options. `diff` adds its report, a bench job
// its rows.
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cmp/compare.h"
#include "core/image.h"
#include "core/progress.h"
#include "core/scene.h"
#include "gl/render.h"

namespace pipeline {

// One rendered image: which renderer and mode made it, and the frame.
struct Render {
    std::string name;                // "reference", "raster-phong", "ray-gouraud", ...
    std::string renderer;            // "ray", "raster" or "external"
    core::ShadingMode shading = core::ShadingMode::Exact;
    core::Frame frame;
    double seconds = 0;              // wall-clock render time (GL context creation included)
    double renderSeconds = 0;        // the renderer's own time: ray tracing and shading, or GL drawing
    uint64_t rays = 0;               // rays cast (ray caster only)
    // External tests (renderer "external"): the file as read, instead of `frame`.
    std::optional<core::Image> image;
    std::filesystem::path file;
};

// Whether the shading modes are drawn by the rasterizer, and why not.
struct RasterChoice {
    bool available = false;          // false: the ray caster's phong/gouraud/flat twins
    std::string fallbackReason;      // why no GL context (when not available)
    std::string glDriver;            // gl::driverText of the driver that will draw (when available)
};

// Tries a GL 3.3 context on `backend` (not when forceRayTwins). Without one it says so in one line
// on stderr, "<who>: no OpenGL context (<why>): using the ray caster's phong/gouraud/flat twins",
// unless !announce (a caller that cannot fall back, and fails with its own one line instead).
RasterChoice chooseRaster(gl::Backend backend, bool forceRayTwins, const std::string& who, bool announce = true);

// The name of a render: "<renderer>-<mode>" ("raster-gouraud", "ray-phong").
std::string renderName(const std::string& renderer, core::ShadingMode shading);

// One frame by the ray caster ("ray", spp samples a pixel, `threads` 0 = all) or the rasterizer
// ("raster", one sample at each pixel centre; one GL context at a time across threads).
Render renderMode(const core::Scene& scene, const std::string& renderer, core::ShadingMode shading, int spp,
                  gl::Backend backend, int threads = 0);

// The one lock every GL render of the pipeline holds: the rasterizer makes a context per render,
// and the drivers' context creation is not something to race from several threads (bench runs
// jobs in parallel).
std::mutex& glMutex();

struct ModesOptions {
    int spp = 1;                     // the reference's samples per pixel (a square)
    gl::Backend backend = gl::Backend::Auto;
    bool raster = true;              // the modes by the rasterizer; false: the ray caster's twins
    // Also render the ray caster's phong (the mesh reference) when the modes are rasterized (with
    // the twins, the mode `phong` is that render).
    bool againstRayPhong = true;
    std::vector<core::ShadingMode> modes = {core::ShadingMode::Phong, core::ShadingMode::Gouraud,
                                            core::ShadingMode::Flat};
    int threads = 0;                 // ray caster threads (0: all)
    core::Progress* bar = nullptr;   // advanced once per render
};

// The reference ("reference", ray exact), then "ray-phong" when asked, then each mode in order.
std::vector<Render> renderModes(const core::Scene& scene, const ModesOptions& options);

// How every test is compared (`compare --mask interior`, all metrics, FLIP heat map, the
// specular/diffuse analyses at `highlightThreshold`); keepMaps keeps the per-pixel maps.
cmp::CompareOptions modeCompareOptions(double highlightThreshold, bool keepMaps);

// One test against one reference, each read as the comparator reads it (an external file as it
// is, our frames with all their layers).
cmp::Report compareRenders(const Render& ref, const Render& test, const cmp::CompareOptions& options);

// One comparison of renders[test] against renders[against].
struct ModeComparison {
    size_t test = 0;
    size_t against = 0;
    cmp::Report report;
};

// Every render after the first against the first (the reference) and against the one named
// "ray-phong" (when there is one and it is not the test itself), in render order. `vertexCounts`
// (width * height, when given): cmp::AnalysisOptions::vertexCounts of the per-vertex tests (our
// Gouraud renders), so their highlights count the vertices inside them.
std::vector<ModeComparison> compareModes(const std::vector<Render>& renders, const cmp::CompareOptions& options,
                                         core::Progress* bar = nullptr,
                                         const std::vector<uint32_t>* vertexCounts = nullptr);

} // namespace pipeline
