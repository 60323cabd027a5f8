#pragma once
// The Embree reference ray caster: one primary ray per pixel centre (or N stratified samples),
// shading by the model of core::shade at every hit (16 hits at once in float where it can,
// rt/packet_shade.h), in the mode asked for.
#include <atomic>
#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/scene.h"

namespace rt {

// How a texture's level of detail gets its screen-space uv derivatives (docs/shading-model.md).
enum class Lod {
    Analytic, // ray differentials: the exact derivative at the sample's own pixel position
    Quad      // GL's way: differences between the pixel centres of the 2x2 quad the pixel is in
};

struct RenderOptions {
    core::ShadingMode shading = core::ShadingMode::Exact;
    int spp = 1;          // a square (1, 4, 9, ...): stratified sub-pixel samples, box filter
    bool shadows = false; // shadow rays for point, spot and distant lights (beyond the local model)
    int threads = 0;      // 0: all hardware threads
    bool progress = true; // a bar on stderr when it is a terminal
    bool allLayers = true; // false: only Frame::color is allocated and filled (PNG output, less memory)
    Lod lod = Lod::Analytic;
    const std::atomic<bool>* cancel = nullptr; // when it turns true the tiles left are skipped and render throws
    // Empty: Embree traces with the CPU's widest instructions; else the widest it may use
    // (EmbreeScene's maxIsa), for the tests of Embree's narrower builds on a wider CPU.
    std::string embreeMaxIsa;
};

struct RenderStats {
    double buildSeconds = 0;   // Embree scene construction (BVH build)
    double renderSeconds = 0;  // tracing and shading, frameSeconds included
    double frameSeconds = 0;   // of renderSeconds: allocating and clearing the frame's layers (fresh pages)
    uint64_t rays = 0;         // primary + shadow rays cast
    uint64_t shadowRays = 0;   // of which shadow rays
};

// Renders every AOV of `scene` at scene.width x scene.height. Throws core::Error on bad options
// (exit 2) or when Embree fails (exit 3, with Embree's message).
core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats = nullptr);

} // namespace rt
