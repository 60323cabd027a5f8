// The render-modes-and-compare core of diff and bench: the references, the shading modes (or their
// ray-caster twins) and their comparisons, each named, rendered and compared one way.
#include "pipeline/render_modes.h"

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "rt/render.h"

namespace pipeline {
std::mutex& glMutex() {
    static std::mutex m;
    return m;
}

RasterChoice chooseRaster(gl::Backend backend, bool forceRayTwins, const std::string& who, bool announce) {
    RasterChoice c;
    std::string why;
    if (forceRayTwins) {
        why = "ray twins asked for";
    } else {
        try {
            c.available = gl::available(backend, &why, &c.glDriver);
        } catch (const core::Error& e) {
            c.available = false;
            why = e.what();
        }
    }
    if (!c.available) {
        c.glDriver.clear();
        c.fallbackReason = why.empty() ? "no OpenGL 3.3 context could be made" : why;
        if (announce)
            std::fprintf(stderr, "%s: no OpenGL context (%s): using the ray caster's phong/gouraud/flat twins\n",
                         who.c_str(), c.fallbackReason.c_str());
    }
    return c;
}

std::string renderName(const std::string& renderer, core::ShadingMode shading) {
    return renderer + "-" + core::toString(shading);
}

Render renderMode(const core::Scene& scene, const std::string& renderer, core::ShadingMode shading, int spp,
                  gl::Backend backend, int threads) {
    Render r;
    r.renderer = renderer;
    r.shading = shading;
    r.name = renderName(renderer, shading);
    auto start = std::chrono::steady_clock::now();
    if (renderer == "ray") {
        rt::RenderOptions o;
        o.shading = shading;
        o.spp = spp;
        o.threads = threads;
        o.progress = false;
        rt::RenderStats stats;
        r.frame = rt::render(scene, o, &stats);
        r.renderSeconds = stats.renderSeconds;
        r.rays = stats.rays;
    } else if (renderer == "raster") {
        gl::RenderOptions o;
        o.shading = shading;
        o.backend = backend;
        gl::RenderStats stats;
        std::lock_guard<std::mutex> lock(glMutex());
        r.frame = gl::render(scene, o, &stats);
        r.renderSeconds = stats.drawSeconds;
    } else {
        core::fail("unknown renderer '" + renderer + "' (allowed: ray, raster)");
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

std::vector<Render> renderModes(const core::Scene& scene, const ModesOptions& options) {
    std::vector<Render> renders;
    auto advance = [&] {
        if (options.bar) options.bar->advance();
    };
    Render ref = renderMode(scene, "ray", core::ShadingMode::Exact, options.spp, options.backend, options.threads);
    ref.name = "reference";
    renders.push_back(std::move(ref));
    advance();
    if (options.againstRayPhong && options.raster) {
        renders.push_back(renderMode(scene, "ray", core::ShadingMode::Phong, 1, options.backend, options.threads));
        advance();
    }
    const std::string testRenderer = options.raster ? "raster" : "ray";
    for (core::ShadingMode m : options.modes) {
        renders.push_back(renderMode(scene, testRenderer, m, 1, options.backend, options.threads));
        advance();
    }
    return renders;
}

cmp::CompareOptions modeCompareOptions(double highlightThreshold, bool keepMaps) {
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior; // silhouette aliasing is coverage, not shading error
    o.keepMaps = keepMaps;
    o.heatmapMetric = cmp::Metric::Flip;
    o.analysis.threshold = highlightThreshold;
    o.analyzeLayers = true;
    return o;
}

cmp::Report compareRenders(const Render& ref, const Render& test, const cmp::CompareOptions& options) {
    auto comparable = [](const Render& r) { return r.image ? *r.image : core::frameAllLayers(r.frame); };
    return cmp::compareImages(comparable(ref), comparable(test), ref.name, test.name, options);
}

std::vector<ModeComparison> compareModes(const std::vector<Render>& renders, const cmp::CompareOptions& options,
                                         core::Progress* bar, const std::vector<uint32_t>* vertexCounts) {
    std::vector<ModeComparison> out;
    if (renders.empty()) return out;
    std::optional<size_t> rayPhong;
    for (size_t i = 0; i < renders.size(); ++i)
        if (renders[i].name == "ray-phong") rayPhong = i;
    for (size_t i = 1; i < renders.size(); ++i) {
        std::vector<size_t> against = {0};
        if (rayPhong && *rayPhong != i) against.push_back(*rayPhong);
        const bool perVertex = renders[i].renderer != "external" && renders[i].shading == core::ShadingMode::Gouraud;
        cmp::CompareOptions o = options;
        if (perVertex && vertexCounts) o.analysis.vertexCounts = *vertexCounts;
        for (size_t a : against) {
            out.push_back({i, a, compareRenders(renders[a], renders[i], o)});
            if (bar) bar->advance();
        }
    }
    return out;
}

} // namespace pipeline
