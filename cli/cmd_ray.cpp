// `shadediff ray SCENE -o OUT`: the Embree reference render (docs/cli.md).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/image.h"
#include "core/image_metadata.h"
#include "core/progress.h"
#include "core/scene.h"
#include "core/texture.h"
#include "rt/render.h"

namespace cli {

namespace {

struct RayArgs {
    std::string scene;
    std::string output;
    std::string shading = "exact";
    int spp = 1;
    bool shadows = false;
    std::string lod = "analytic";
    std::optional<int> width;
    std::optional<int> height;
    int threads = 0;
    std::optional<std::string> aov;
    bool stats = false;
};

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

int runRay(const RayArgs& a) {
    using Clock = std::chrono::steady_clock;
    auto start = Clock::now();
    namespace fs = std::filesystem;
    const fs::path out(a.output);

    // Everything that can be checked before the (long) render is checked first.
    rt::RenderOptions options;
    options.shading = core::parseShadingMode(a.shading);
    core::checkSpp(a.spp, "--spp");
    options.spp = a.spp;
    core::checkThreads(a.threads, "--threads");
    options.threads = a.threads;
    options.shadows = a.shadows;
    if (a.lod != "analytic" && a.lod != "quad") core::fail("--lod '" + a.lod + "': must be analytic or quad");
    options.lod = a.lod == "quad" ? rt::Lod::Quad : rt::Lod::Analytic;
    options.progress = core::Progress::enabled();
    if (a.aov) core::checkAovName(*a.aov, "--aov");
    if (a.width) core::checkImageSide(*a.width, "--width");
    if (a.height) core::checkImageSide(*a.height, "--height");
    fs::path folder = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    std::error_code ec;
    if (!fs::is_directory(folder, ec))
        core::failEnvironment(out.string() + ": output folder " + folder.string() + " does not exist");
    core::checkNotOverwritingInput(out, {fs::path(a.scene)});
    // An 8-bit file of the total needs only the colour layer: render just that (a quarter of the
    // memory of every AOV at 1080p) and encode it here as core::writeFrame would.
    const std::string ext = lower(out.extension().string());
    const bool eightBitTotal = (ext == ".png" || ext == ".jpg" || ext == ".jpeg") && (!a.aov || *a.aov == "color");
    options.allLayers = !eightBitTotal;

    core::Scene scene = core::loadScene(a.scene);
    core::checkNotOverwritingInput(out, scene.inputs); // textures, OBJ and MTL files too
    if (a.width || a.height) core::setImageSize(scene, a.width.value_or(scene.width), a.height.value_or(scene.height));
    auto loaded = Clock::now();

    rt::RenderStats stats;
    core::Frame frame = rt::render(scene, options, &stats);
    auto rendered = Clock::now();
    if (eightBitTotal) {
        core::Image img;
        img.width = frame.width;
        img.height = frame.height;
        img.channels = {"R", "G", "B"};
        img.linear = false;
        img.pixels.resize(frame.pixelCount() * 3);
        for (size_t i = 0; i < frame.pixelCount(); ++i)
            for (int k = 0; k < 3; ++k) img.pixels[3 * i + size_t(k)] = core::linearToSrgb(frame.color[i][k]);
        core::writeImage(img, out);
    } else {
        core::writeFrame(frame, out, a.aov, core::objectNames(scene));
    }
    auto written = Clock::now();

    if (a.stats) {
        auto secs = [](Clock::time_point x, Clock::time_point y) { return std::chrono::duration<double>(y - x).count(); };
        std::printf("scene      %s (%zu objects, %zu triangles, %zu lights, %dx%d, %s, spp %d%s)\n", a.scene.c_str(),
                    scene.objects.size(), scene.triangleCount(), scene.lights.size(), scene.width, scene.height,
                    core::toString(options.shading), options.spp, options.shadows ? ", shadows" : "");
        std::printf("load       %.3f s\n", secs(start, loaded));
        std::printf("bvh        %.3f s\n", stats.buildSeconds);
        std::printf("render     %.3f s\n", stats.renderSeconds);
        std::printf("write      %.3f s\n", secs(rendered, written));
        std::printf("total      %.3f s\n", secs(start, written));
        std::printf("rays       %llu (%llu shadow)\n", static_cast<unsigned long long>(stats.rays),
                    static_cast<unsigned long long>(stats.shadowRays));
        std::printf("Mrays/s    %.2f\n", stats.renderSeconds > 0 ? double(stats.rays) / stats.renderSeconds * 1e-6 : 0.0);
    }
    return core::kExitOk;
}

} // namespace

Command addRayCommand(CLI::App& root) {
    auto args = std::make_shared<RayArgs>();
    Command cmd;
    CLI::App* app = root.add_subcommand("ray", "Render the Embree reference image (every AOV into an EXR)");
    app->add_option("scene", args->scene, "scene file (JSON)")->required();
    app->add_option("-o,--output", args->output, "output image: .exr gets every AOV as layers")->required();
    app->add_option("--shading", args->shading, "exact | phong | gouraud | flat (default exact)");
    app->add_option("--spp", args->spp, "samples per pixel, a perfect square (stratified, box filter)");
    app->add_flag("--shadows", args->shadows, "shadow rays for point, spot and distant lights (beyond the local model)");
    app->add_option("--lod", args->lod, "texture level of detail: analytic (ray differentials, default) | quad (GL's 2x2 pixel quads)");
    app->add_option("--width", args->width, "image width in pixels (overrides the scene)");
    app->add_option("--height", args->height, "image height in pixels (overrides the scene)");
    app->add_option("--threads", args->threads, "worker threads (0: all)");
    app->add_option("--aov", args->aov, "write one layer: color, ambient, diffuse, specular, emission, normal, depth, object, uv");
    app->add_flag("--stats", args->stats, "print load, BVH build and render times, rays and Mrays/s");
    cmd.app = app;
    cmd.run = [args]() { return runRay(*args); };
    return cmd;
}

} // namespace cli
