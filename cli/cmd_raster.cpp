// `shadediff raster SCENE -o OUT`: the OpenGL rasterizer (flat, Gouraud, Phong) on one scene.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/image.h"
#include "core/image_metadata.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "gl/context.h"
#include "gl/render.h"

namespace cli {

namespace {

struct RasterArgs {
    std::string scene;
    std::string output;
    std::string shading = "phong";
    std::string backend = "auto";
    std::optional<std::string> device;
    bool listDevices = false;
    std::optional<int> width;
    std::optional<int> height;
    std::optional<std::string> aov;
    int msaa = 1;
    bool verbose = false;
    bool stats = false;
    std::string shader; // --shader FILE.glsl (docs/external.md)
};

// --list-devices: one line per EGL device on stdout, "INDEX KIND DRM-FILE GL_RENDERER ...".
int listDevices() {
    std::vector<gl::EglDevice> devices = gl::listEglDevices();
    std::printf("%zu EGL device%s\n", devices.size(), devices.size() == 1 ? "" : "s");
    for (const gl::EglDevice& d : devices)
        std::printf("%d  %s  %s  %s\n", d.index, d.software ? "software" : "hardware",
                    d.drmFile.empty() ? "-" : d.drmFile.c_str(),
                    d.renderer.empty() ? ("no OpenGL 3.3 core context: " + d.problem).c_str()
                                       : gl::driverText(d.vendor, d.renderer, d.version).c_str());
    std::fflush(stdout);
    if (std::ferror(stdout)) core::failEnvironment("--list-devices: cannot write to stdout");
    return core::kExitOk;
}

int runRaster(const RasterArgs& a) {
    if (a.listDevices) {
        if (!a.scene.empty() || !a.output.empty() || a.device)
            core::fail("--list-devices takes no scene, --output or --device");
        return listDevices();
    }
    if (a.scene.empty()) core::fail("raster: the SCENE argument is required");
    if (a.output.empty()) core::fail("raster: --output is required");
    // Options first (exit 2), then the scene, then GL (exit 3): the cheapest check fails first.
    gl::RenderOptions options;
    options.shading = core::parseShadingMode(a.shading);
    if (options.shading == core::ShadingMode::Exact)
        core::fail("--shading exact is ray-only; raster takes phong, gouraud or flat");
    options.backend = gl::parseBackend(a.backend, "--backend");
    if (!a.shader.empty()) {
        options.shaderFile = a.shader;
        options.shaderSource = gl::readUserShader(a.shader);
    }
    if (a.device) {
        if (a.device->find_first_not_of(" \t") == std::string::npos)
            core::fail("--device '" + *a.device + "': empty (give an index or a name from --list-devices)");
        if (options.backend == gl::Backend::Glfw) core::fail("--device picks an EGL device: it needs --backend egl");
        options.device = *a.device;
    }
    options.msaa = a.msaa;
    options.verbose = a.verbose;
    core::checkMsaa(a.msaa, "--msaa");
    if (a.aov) core::checkAovName(*a.aov, "--aov");
    if (a.width) core::checkImageSide(*a.width, "--width");
    if (a.height) core::checkImageSide(*a.height, "--height");
    std::filesystem::path out = a.output;
    std::filesystem::path folder = out.has_parent_path() ? out.parent_path() : std::filesystem::path(".");
    if (!std::filesystem::is_directory(folder))
        core::failEnvironment(out.string() + ": the output folder " + folder.string() + " does not exist");
    core::checkNotOverwritingInput(out, {a.scene});

    core::Scene scene = core::loadScene(a.scene);
    core::checkNotOverwritingInput(out, scene.inputs); // textures, OBJ and MTL files too
    if (a.width || a.height) core::setImageSize(scene, a.width.value_or(scene.width), a.height.value_or(scene.height));

    gl::RenderStats stats;
    core::Frame frame = gl::render(scene, options, &stats);
    core::writeFrame(frame, out, a.aov, core::objectNames(scene));
    if (a.stats)
        std::fprintf(stderr,
                     "shadediff: raster: %s (%s, %s), %dx%d, %s: context %.3f s, upload %.3f s, "
                     "draw %.3f s, readback %.3f s\n",
                     stats.backend.c_str(), stats.renderer.c_str(), stats.version.c_str(), scene.width,
                     scene.height, core::toString(options.shading), stats.contextSeconds, stats.uploadSeconds,
                     stats.drawSeconds, stats.readbackSeconds);
    return core::kExitOk;
}

} // namespace

Command addRasterCommand(CLI::App& root) {
    auto args = std::make_shared<RasterArgs>();
    Command cmd;
    cmd.app = root.add_subcommand("raster", "Render a scene with the OpenGL rasterizer (flat, Gouraud or Phong)");
    CLI::App& app = *cmd.app;
    app.add_option("scene", args->scene, "Scene file (JSON); required unless --list-devices");
    app.add_option("-o,--output", args->output, "Output image: .exr gets every AOV as layers (required)");
    app.add_option("--shading", args->shading, "phong | gouraud | flat (default phong)");
    app.add_option("--backend", args->backend, "auto | egl | glfw (default auto: EGL without DISPLAY)");
    app.add_option("--device", args->device,
                   "EGL device to draw on: an index or a name from --list-devices (implies EGL)");
    app.add_flag("--list-devices", args->listDevices, "List the EGL devices (index, kind, DRM file, driver) and exit");
    app.add_option("--width", args->width, "Image width in pixels (overrides the scene)");
    app.add_option("--height", args->height, "Image height in pixels (overrides the scene)");
    app.add_option("--aov", args->aov, "Write this layer instead of the total (non-EXR outputs)");
    app.add_option("--shader", args->shader, "GLSL file defining userShade(): replaces our lighting (phong, flat)");
    app.add_option("--msaa", args->msaa, "Samples per pixel (default 1: the pixel centre)");
    app.add_flag("--verbose", args->verbose, "Print the GL backend, renderer and version on stderr");
    app.add_flag("--stats", args->stats, "Print context, upload, draw and readback times on stderr");
    cmd.run = [args]() { return runRaster(*args); };
    return cmd;
}

} // namespace cli
