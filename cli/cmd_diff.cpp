// `shadediff diff SCENE --out DIR`: the main job (docs/cli.md). Parsing only; the work is
// pipeline::runDiff.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cmp/junit.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/output_file.h"
#include "core/scene.h"
#include "pipeline/diff.h"

namespace cli {
namespace {

struct DiffArgs {
    std::string scene;
    std::string out;
    std::optional<int> width, height;
    int spp = 1;
    std::string backend = "auto";
    bool noRayPhong = false;
    double highlightThreshold = 0.1;
    std::vector<std::string> tests; // --test NAME=FILE, as given
    std::vector<std::string> shaders; // --shader NAME=FILE.glsl, as given
    bool testsOnly = false;
    std::vector<std::string> failOn, warnOn;
    std::string junit;
};

// --test NAME=FILE: the external images (issue 14); names are checked by pipeline::runDiff.
std::vector<pipeline::ExternalTest> parseExternalTests(const std::vector<std::string>& given,
                                                      const std::string& flag = "--test", const char* example = "mine.exr") {
    std::vector<pipeline::ExternalTest> out;
    for (const std::string& g : given) {
        const size_t eq = g.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == g.size())
            core::fail(flag + " '" + g + "': expected NAME=FILE (for example " + flag + " mine=" + example + ")");
        out.push_back({g.substr(0, eq), g.substr(eq + 1)});
    }
    return out;
}

int runDiffCommand(const DiffArgs& a) {
    pipeline::DiffOptions o;
    o.out = a.out;
    if (a.width) core::checkImageSide(*a.width, "--width");
    if (a.height) core::checkImageSide(*a.height, "--height");
    core::checkSpp(a.spp, "--spp");
    cmp::checkHighlightThreshold(a.highlightThreshold, "--highlight-threshold");
    o.spp = a.spp;
    o.backend = gl::parseBackend(a.backend, "--backend");
    o.againstRayPhong = !a.noRayPhong;
    o.highlightThreshold = a.highlightThreshold;
    o.tests = parseExternalTests(a.tests);
    o.shaders = parseExternalTests(a.shaders, "--shader", "mine.glsl");
    o.ownTests = !a.testsOnly;
    if (a.testsOnly && o.tests.empty() && o.shaders.empty())
        core::fail("--tests-only: give at least one --test NAME=FILE or --shader NAME=FILE.glsl");
    for (const std::string& e : a.failOn) o.conditions.push_back(cmp::parseCondition(e, true, "--fail-on"));
    for (const std::string& e : a.warnOn) o.conditions.push_back(cmp::parseCondition(e, false, "--warn-on"));
    core::Scene scene = core::loadScene(a.scene);
    if (!a.junit.empty()) core::checkOutputs({a.junit}, scene.inputs);
    if (a.width || a.height) core::setImageSize(scene, a.width.value_or(scene.width), a.height.value_or(scene.height));
    pipeline::DiffResult result = pipeline::runDiff(scene, a.scene, o);
    if (!a.junit.empty()) {
        std::vector<cmp::JunitCase> cases;
        for (const pipeline::DiffEntry& e : result.entries)
            cases.push_back({e.test + "-vs-" + e.against, &e.report, &e.judgement});
        core::writeTextFile(a.junit, cmp::junitXml("diff", cases));
    }
    std::fputs(pipeline::diffSummary(result).c_str(), stdout);
    std::printf("report: %s\n", result.html.string().c_str());
    return result.verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
}

} // namespace

Command addDiffCommand(CLI::App& root) {
    auto args = std::make_shared<DiffArgs>();
    Command cmd;
    CLI::App* app = root.add_subcommand(
        "diff", "The main job: ray-traced reference vs raster phong, gouraud and flat, compared, with a report");
    app->add_option("SCENE", args->scene, "scene file (JSON)")->required();
    app->add_option("--out", args->out, "output folder: report.html, report.json, images and maps")->required();
    app->add_option("--width", args->width, "image width in pixels (default: the scene's)");
    app->add_option("--height", args->height, "image height in pixels (default: the scene's)");
    app->add_option("--spp", args->spp, "reference samples per pixel, a square (1, 4, 9, ...)");
    app->add_option("--backend", args->backend, "GL context: auto | egl | glfw");
    app->add_flag("--no-ray-phong", args->noRayPhong, "skip the comparisons against the ray caster's phong");
    app->add_option("--highlight-threshold", args->highlightThreshold,
                    "highlight pixels: reference luminance >= this fraction of its maximum (default 0.1)");
    app->add_option("--test", args->tests, "NAME=FILE: also compare this image (PNG, EXR, ...; repeatable)");
    app->add_option("--shader", args->shaders, "NAME=FILE.glsl: also compare raster phong with this lighting function (repeatable)");
    app->add_flag("--tests-only", args->testsOnly, "compare only the --test images (no raster phong/gouraud/flat)");
    app->add_option("--fail-on", args->failOn,
                    "exit 1 when '[NAME:] METRIC OP NUMBER' holds for a comparison (NAME: a test such as "
                    "raster-gouraud, or raster-gouraud-vs-reference; none = every comparison); repeatable")
        ->allow_extra_args(false);
    app->add_option("--warn-on", args->warnOn, "print WARN when '[NAME:] METRIC OP NUMBER' holds; repeatable")
        ->allow_extra_args(false);
    app->add_option("--junit", args->junit, "also write JUnit XML: one test case per comparison, with its metrics and verdict");
    cmd.app = app;
    cmd.run = [args]() { return runDiffCommand(*args); };
    return cmd;
}

} // namespace cli
