// gl::render: one context, one upload, one frame, one readback, each timed.
#include "gl/render.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "core/error.h"
#include "core/format.h"
#include "core/input_file.h"
#include "core/limits.h"
#include "gl/context.h"
#include "gl/renderer.h"

namespace gl {
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The farthest view depth a D32F depth buffer keeps apart from its clear value, as a multiple of
// near. glm::perspective puts a surface at view depth d at window depth
// far / (far - near) (1 - near / d), about 1 - near / d; the vertex shader forms it in float, whose
// steps just below 1 are 2^-24, and the rounding of clip z (relative 2^-24 of d) is as large. So
// once d passes about 2^24 near (1.7e7 near) the depth rounds to 1.0, the clear value, fails
// GL_LESS and the surface is not drawn at all (measured: at near 1e-9 nothing beyond 0.017).
// 2^20 leaves a margin of 16 float steps below 1: a surface there is drawn, and depths still
// separate surfaces about d / 16 apart (one step is d^2 2^-24 / near world units).
constexpr double kDepthRangeOverNear = double(1 << 20);

// Fails (exit 2) when some object reaches farther from the eye than the depth buffer resolves for
// the scene's near plane, rather than drawing an image with that geometry silently missing. The
// reach is the largest view depth of the corners of each object's world bounding box, at most far
// (both renderers clip there).
void checkDepthRange(const core::Scene& scene) {
    const core::Camera& c = scene.camera;
    const glm::dvec3 eye(c.eye), forward(glm::normalize(glm::dvec3(c.target) - eye));
    double reach = 0;
    for (const core::Object& o : scene.objects) {
        const core::Bounds b = core::meshBounds(o.mesh);
        if (b.empty()) continue;
        for (int i = 0; i < 8; ++i) {
            glm::dvec3 p(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
            reach = std::max(reach, glm::dot(p - eye, forward));
        }
    }
    reach = std::min(reach, double(c.far));
    const double limit = double(c.near) * kDepthRangeOverNear;
    if (reach <= limit) return;
    const std::string where = scene.file.empty() ? std::string("camera near") : scene.file.string() + ": /camera/near";
    core::fail(where + " " + core::fmt("%.3g", c.near) + ": the rasterizer's 32-bit float depth buffer cannot separate depths beyond " +
               core::fmt("%.3g", limit) + " from the far plane, and the scene reaches " + core::fmt("%.3g", reach) + "; raise near to at least " +
               core::fmt("%.3g", reach / kDepthRangeOverNear * 1.01));
}

} // namespace

Backend parseBackend(const std::string& name, std::string_view what) {
    if (name == "auto") return Backend::Auto;
    if (name == "egl") return Backend::Egl;
    if (name == "glfw") return Backend::Glfw;
    core::fail(std::string(what) + ": unknown backend '" + name + "' (allowed: auto, egl, glfw)");
}

void checkUserShaderText(const std::string& file, const std::string& source) {
    // A byte-order mark anywhere (files joined by hand carry one inside), or its first two bytes
    // without the third (EF BB then a byte that continues no UTF-8 character): Mesa silently drops
    // the declaration after it, and the link error then names userShade.
    for (size_t at = source.find("\xEF\xBB"); at != std::string::npos; at = source.find("\xEF\xBB", at + 1)) {
        const bool whole = at + 2 < source.size() && source[at + 2] == '\xBF';
        const bool partial = at + 2 >= source.size() || (static_cast<unsigned char>(source[at + 2]) & 0xC0) != 0x80;
        if (!whole && !partial) continue; // EF BB 80..BE: a character (Arabic presentation forms), in a comment
        const std::string what = whole ? "a UTF-8 byte-order mark" : "the first 2 bytes of a UTF-8 byte-order mark";
        const std::string where =
            at == 0 ? "starts with " + what
                    : "holds " + what + " at byte offset " + std::to_string(at) + " (line " +
                          std::to_string(1 + std::count(source.begin(), source.begin() + long(at), '\n')) + ")";
        core::fail(file + ": " + where + ", which GLSL does not allow; save it as UTF-8 without BOM (or remove " +
                   "the bytes: LC_ALL=C sed -i 's/\\xEF\\xBB\\xBF\\?//g' FILE)");
    }
}

std::string readUserShader(const std::string& file) {
    std::string source = core::readInputFile(file, "shader file");
    checkUserShaderText(file, source);
    return source;
}

core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats) {
    // Bad options are exit 2 before any context is tried (exit 3 would hide them).
    if (options.shading == core::ShadingMode::Exact)
        core::fail("shading mode 'exact' is ray-only; the rasterizer takes phong, gouraud or flat");
    if (!options.shaderFile.empty()) checkUserShaderText(options.shaderFile, options.shaderSource);
    core::checkMsaa(options.msaa);
    core::checkImageSize(scene.width, scene.height);
    checkDepthRange(scene);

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
