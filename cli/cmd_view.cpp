// `shadediff view SCENE`: the interactive GLFW viewer of the rasterizer.
#include <filesystem>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "gl/viewer.h"

namespace cli {

namespace {

struct ViewArgs {
    std::string scene;
    std::string shading = "phong";
    int frames = 0;
    std::string screenshot;
    bool verbose = false;
};

int runView(const ViewArgs& a) {
    gl::ViewerOptions options;
    options.shading = core::parseShadingMode(a.shading);
    if (options.shading == core::ShadingMode::Exact)
        core::fail("--shading exact is ray-only; view takes phong, gouraud or flat");
    if (a.frames < 0) core::fail("--frames " + std::to_string(a.frames) + ": must be >= 0");
    options.frames = a.frames;
    options.verbose = a.verbose;
    if (!a.screenshot.empty()) {
        options.screenshot = a.screenshot;
        std::filesystem::path folder = options.screenshot.has_parent_path() ? options.screenshot.parent_path()
                                                                            : std::filesystem::path(".");
        if (!std::filesystem::is_directory(folder))
            core::failEnvironment(a.screenshot + ": the output folder " + folder.string() + " does not exist");
        core::checkNotOverwritingInput(options.screenshot, {a.scene});
    }
    core::Scene scene = core::loadScene(a.scene);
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
                "A next AOV, S screenshot, Esc/Q quit");
    CLI::App& app = *cmd.app;
    app.add_option("scene", args->scene, "Scene file (JSON)")->required();
    app.add_option("--shading", args->shading, "Start mode: phong | gouraud | flat (default phong)");
    app.add_option("--frames", args->frames, "Close after N frames (0: run until closed)");
    app.add_option("--screenshot", args->screenshot, "PNG file for the last frame and for key S");
    app.add_flag("--verbose", args->verbose, "Print the GL renderer and version on stderr");
    cmd.run = [args]() { return runView(*args); };
    return cmd;
}

} // namespace cli
