// `shadediff view SCENE`: the interactive GLFW viewer of the rasterizer.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "cmp/compare.h"
#include "cmp/maps.h"
#include "core/scene.h"
#include "gl/viewer.h"
#include "gl/viewer_keys.h"
#include "rt/render.h"

namespace cli {

namespace {

struct ViewArgs {
    std::string scene;
    std::string shading = "phong";
    int frames = 0;
    std::string screenshot;
    std::string keys;
    bool keysGiven = false;
    std::string shotDir = ".";
    bool noHud = false;
    bool verbose = false;
    bool stats = false;
};

int runView(const ViewArgs& a) {
    gl::ViewerOptions options;
    options.shading = core::parseShadingMode(a.shading);
    if (options.shading == core::ShadingMode::Exact)
        core::fail("--shading exact is ray-only; view takes phong, gouraud or flat");
    if (a.frames < 0) core::fail("--frames " + std::to_string(a.frames) + ": must be >= 0");
    options.frames = a.frames;
    options.verbose = a.verbose;
    options.stats = a.stats;
    // The script before anything else that needs the display: a bad one is exit 2 everywhere.
    if (a.keysGiven) options.keys = gl::parseKeyScript(a.keys);
    options.hud = !a.noHud;
    options.drawText = [](core::Image& image, int x, int y, const std::string& text) {
        cmp::drawText(image, x, y, text, glm::vec3(1.0f));
    };
    options.renderReference = [](const core::Scene& scene, core::ShadingMode mode) {
        rt::RenderOptions o;
        o.shading = mode;
        o.progress = false;
        o.allLayers = true; // the specular layer for the live metrics
        // One hardware thread is left to the window, so that interaction stays smooth.
        o.threads = int(std::max(std::thread::hardware_concurrency(), 2u) - 1);
        return rt::render(scene, o);
    };
    // The metrics `compare` prints, through the same function (cmp::compareImages).
    options.liveMetrics = [](const core::Frame& reference, const core::Frame& raster) {
        cmp::CompareOptions o;
        o.metrics = {cmp::Metric::Rmse, cmp::Metric::Flip};
        cmp::Report r = cmp::compareImages(core::frameAllLayers(reference), core::frameAllLayers(raster), "reference",
                                           "raster", o);
        const double nan = std::nan("");
        return gl::liveMetricsLine(r.metrics.rmse.value_or(nan), r.metrics.flip.value_or(nan),
                                   r.specular ? r.specular->loss : nan, r.specular ? r.specular->highlightsMissed : 0,
                                   r.specular ? r.specular->highlights.size() : 0);
    };
    options.colorMap = [](float t) { return cmp::magma(t); };
    options.shotFolder = a.shotDir;
    if (!std::filesystem::is_directory(options.shotFolder))
        core::failEnvironment("--shot-dir " + a.shotDir + (std::filesystem::exists(options.shotFolder)
                                                                ? ": not a folder"
                                                                : ": the folder does not exist"));
    if (!a.screenshot.empty()) {
        options.screenshot = a.screenshot;
        // What is at the path, before its extension: the write replaces a file or a link, never
        // a folder (a FIFO, device or socket is refused by checkNotOverwritingInput below).
        std::error_code ec;
        if (std::filesystem::is_directory(options.screenshot, ec))
            core::fail("--screenshot " + a.screenshot + ": is an existing folder");
        std::filesystem::path folder = options.screenshot.has_parent_path() ? options.screenshot.parent_path()
                                                                            : std::filesystem::path(".");
        if (!std::filesystem::is_directory(folder))
            core::failEnvironment(a.screenshot + ": the output folder " + folder.string() + " does not exist");
        core::checkNotOverwritingInput(options.screenshot, {a.scene});
        core::checkImageOutputName(options.screenshot); // after: naming the scene says that first
    }
    core::Scene scene = core::loadScene(a.scene);
    // Key S's names are checked against the scene's files when each is written; its folder is
    // checked here, before any window opens.
    // Every file the scene read (textures, OBJ, MTL), also through a link: before any window opens.
    if (!a.screenshot.empty()) core::checkNotOverwritingInput(options.screenshot, scene.inputs);
    gl::runViewer(scene, options);
    return core::kExitOk;
}

} // namespace

Command addViewCommand(CLI::App& root) {
    auto args = std::make_shared<ViewArgs>();
    Command cmd;
    cmd.app = root.add_subcommand(
        "view", "Interactive window: drag to orbit, wheel to zoom, 1/2/3 flat/Gouraud/Phong, B Blinn-Phong, "
                "A next AOV, H keys, S screenshot, Esc/Q quit");
    CLI::App& app = *cmd.app;
    app.add_option("scene", args->scene, "Scene file (JSON)")->required();
    app.add_option("--shading", args->shading, "Start mode: phong | gouraud | flat (default phong)");
    app.add_option("--frames", args->frames, "Close after N frames (0: run until closed)");
    app.add_option("--screenshot", args->screenshot, "PNG file for the last frame");
    app.add_option("--keys", args->keys, "Key script run one step a frame: \"2,wait 10,S,A,S\" (keys " +
                                              gl::keyScriptNames() + ", wait N frames); the window closes after it")
        ->each([args](const std::string&) { args->keysGiven = true; });
    app.add_option("--shot-dir", args->shotDir, "Folder for key S's screenshots shot-0001.png, ... (default .)");
    app.add_flag("--no-hud", args->noHud, "Leave the HUD (mode, AOV, triangles, frame time) out of the window");
    app.add_flag("--verbose", args->verbose, "Print the GL renderer and version on stderr");
    app.add_flag("--stats", args->stats, "Print the median frame times, with and without a reference render, at the end");
    cmd.run = [args]() { return runView(*args); };
    return cmd;
}

} // namespace cli
