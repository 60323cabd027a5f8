#pragma once
// The OpenGL 3.3 core rasterizer: draws core's world-space meshes with the flat, Gouraud or Phong
// shader into float render targets (one per AOV) and reads them back.
#include <string>
#include <string_view>

#include "core/image.h"
#include "core/scene.h"

namespace gl {

enum class Backend { Auto, Egl, Glfw };
// "auto" | "egl" | "glfw"; else core::Error "WHAT: unknown backend 'x' (allowed: ...)", WHAT the setting
// as the caller spells it: "--backend" on the command line, "backend" in Python (as core/limits.h).
Backend parseBackend(const std::string& name, std::string_view what = "backend");

struct RenderOptions {
    core::ShadingMode shading = core::ShadingMode::Phong; // Exact is refused (exit 2)
    Backend backend = Backend::Auto;
    std::string device;   // non-empty: this EGL device only (an index or name, gl::selectEglDevice)
    int msaa = 1;         // samples per pixel (1: one sample at the pixel centre)
    bool verbose = false; // print the backend, device and driver (driverText) on stderr
    // A user's lighting function (`--shader FILE.glsl`, docs/external.md): replaces ours in the
    // flat and phong modes (gouraud is refused, exit 2). Empty file: our lighting.
    std::string shaderFile;
    std::string shaderSource;
};

// A user shader's text as read from `file` (core::readInputFile, "shader file"), checked by
// checkUserShaderText: what `--shader` and Python's shader= load.
std::string readUserShader(const std::string& file);
// Refuses (exit 2, one line naming `file`) what GLSL cannot take and the compiler would misreport:
// a UTF-8 byte-order mark, or its first 2 bytes, anywhere in it (the compiler's log says
// "userShade not defined").
void checkUserShaderText(const std::string& file, const std::string& source);

struct RenderStats {
    std::string backend;        // "egl" or "glfw"
    std::string attempt;        // which EGL platform or device, or GLFW, in words
    std::string vendor;         // GL_VENDOR
    std::string renderer;       // GL_RENDERER
    std::string version;        // GL_VERSION
    double contextSeconds = 0;  // context creation
    double uploadSeconds = 0;   // buffers, textures, shaders
    double drawSeconds = 0;     // the frame (glFinish'ed)
    double readbackSeconds = 0; // glReadPixels of every layer
};

// Renders every AOV of `scene`. Throws core::Error with exit 3 when no GL 3.3 core context can be
// made (the message says what was tried and how to get one), exit 2 on bad options.
core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats = nullptr);

// True when a GL 3.3 context can be made with `backend` (for diff's fallback to the ray twins);
// on false, `why` holds the reason; on true, `driver` gets its driverText.
bool available(Backend backend, std::string* why = nullptr, std::string* driver = nullptr);

// "GL_VENDOR v, GL_RENDERER r, GL_VERSION s": how `raster --verbose` and the diff report name the
// driver that drew.
std::string driverText(const std::string& vendor, const std::string& renderer, const std::string& version);

} // namespace gl
