// gl::render: one context, one upload, one frame, one readback, each timed.
#include "gl/render.h"

#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "core/limits.h"
#include "gl/context.h"
#include "gl/renderer.h"

namespace gl {
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace

Backend parseBackend(const std::string& name) {
    if (name == "auto") return Backend::Auto;
    if (name == "egl") return Backend::Egl;
    if (name == "glfw") return Backend::Glfw;
    core::fail("--backend: unknown backend '" + name + "' (allowed: auto, egl, glfw)");
}

core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats) {
    // Bad options are exit 2 before any context is tried (exit 3 would hide them).
    if (options.shading == core::ShadingMode::Exact)
        core::fail("shading mode 'exact' is ray-only; the rasterizer takes phong, gouraud or flat");
    core::checkMsaa(options.msaa);
    core::checkImageSize(scene.width, scene.height);

    auto t0 = std::chrono::steady_clock::now();
    Context context(options.backend, options.device);
    double contextSeconds = secondsSince(t0);
    if (options.verbose)
        std::fprintf(stderr, "shadediff: raster: %s via %s: %s\n", context.backend().c_str(), context.attempt().c_str(),
                     driverText(context.vendor(), context.renderer(), context.version()).c_str());

    t0 = std::chrono::steady_clock::now();
    const UserShader user{options.shaderFile, options.shaderSource};
    SceneRenderer renderer(scene, scene.width, scene.height, options.msaa, options.shaderFile.empty() ? nullptr : &user);
    renderer.prepare(options.shading);
    SceneRenderer::finish();
    double uploadSeconds = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    FrameParams params;
    params.shading = options.shading;
    params.specularModel = scene.specularModel;
    params.camera = scene.camera;
    renderer.draw(params);
    SceneRenderer::finish();
    double drawSeconds = secondsSince(t0);

    t0 = std::chrono::steady_clock::now();
    core::Frame frame = renderer.readback();
    double readbackSeconds = secondsSince(t0);

    if (stats) {
        stats->backend = context.backend();
        stats->attempt = context.attempt();
        stats->vendor = context.vendor();
        stats->renderer = context.renderer();
        stats->version = context.version();
        stats->contextSeconds = contextSeconds;
        stats->uploadSeconds = uploadSeconds;
        stats->drawSeconds = drawSeconds;
        stats->readbackSeconds = readbackSeconds;
    }
    return frame;
}

std::string driverText(const std::string& vendor, const std::string& renderer, const std::string& version) {
    return "GL_VENDOR " + vendor + ", GL_RENDERER " + renderer + ", GL_VERSION " + version;
}

bool available(Backend backend, std::string* why, std::string* driver) {
    try {
        Context context(backend);
        if (driver) *driver = driverText(context.vendor(), context.renderer(), context.version());
        return true;
    } catch (const core::Error& e) {
        if (why) *why = e.what();
        return false;
    }
}

} // namespace gl
