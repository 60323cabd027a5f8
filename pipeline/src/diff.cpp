// The diff job: one scene, the ray-traced reference and the shading modes, compared and reported.
#include "pipeline/diff.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image_metadata.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "core/progress.h"
#include "diff_files.h"
#include "rt/embree_scene.h"
#include "rt/render.h"

namespace pipeline {
namespace fs = std::filesystem;

Render renderOne(const core::Scene& scene, const std::string& renderer, core::ShadingMode shading, int spp,
                 gl::Backend backend, bool progress) {
    Render r;
    r.renderer = renderer;
    r.shading = shading;
    r.name = renderer + "-" + core::toString(shading);
    auto start = std::chrono::steady_clock::now();
    if (renderer == "ray") {
        rt::RenderOptions o;
        o.shading = shading;
        o.spp = spp;
        o.progress = progress;
        r.frame = rt::render(scene, o);
    } else if (renderer == "raster") {
        gl::RenderOptions o;
        o.shading = shading;
        o.backend = backend;
        r.frame = gl::render(scene, o);
    } else {
        core::fail("diff: unknown renderer '" + renderer + "' (allowed: ray, raster)");
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

cmp::Report compareFrames(const core::Frame& ref, const core::Frame& test, const std::string& refName,
                          const std::string& testName, double highlightThreshold) {
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior; // silhouette aliasing is coverage, not shading error
    o.keepMaps = true;
    o.heatmapMetric = cmp::Metric::Flip;
    o.analysis.threshold = highlightThreshold;
    return cmp::compareImages(core::frameAllLayers(ref), core::frameAllLayers(test), refName, testName, o);
}

namespace {

// A note on stderr, only on a terminal (progress), so pipes and logs stay clean.
void say(bool progress, const std::string& text) {
    if (progress) std::fprintf(stderr, "diff: %s\n", text.c_str());
}

// --- external tests (`diff --test NAME=FILE`)

// The names our own renders take, which an external test may not.
std::vector<std::string> ownRenderNames() {
    std::vector<std::string> names = {"reference", "ray-phong"};
    for (const char* renderer : {"raster", "ray"})
        for (core::ShadingMode m : {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat})
            names.push_back(std::string(renderer) + "-" + core::toString(m));
    return names;
}

// Checks the names before anything is read or rendered (exit 2).
void checkExternalNames(const std::vector<ExternalTest>& tests, size_t shadersFrom) {
    const std::vector<std::string> ours = ownRenderNames();
    // Names become file names (NAME.png, NAME-vs-AGAINST-MAP.png): compared without case, as
    // macOS and Windows file systems do, and never holding "-vs-", which would let one test's
    // file name be another's map.
    auto folded = [](std::string n) {
        for (char& c : n) c = char(std::tolower(static_cast<unsigned char>(c)));
        return n;
    };
    for (size_t i = 0; i < tests.size(); ++i) {
        const std::string& n = tests[i].name;
        const std::string flag = i < shadersFrom ? "--test" : "--shader";
        const bool charsOk = !n.empty() && n.size() <= 64 && std::all_of(n.begin(), n.end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
        }) && n[0] != '.';
        if (!charsOk)
            core::fail(flag + " '" + n + "=" + tests[i].file.string() +
                       "': the name must be 1 to 64 of A-Z a-z 0-9 - _ . (not starting with '.')");
        if (folded(n).find("-vs-") != std::string::npos)
            core::fail(flag + " " + n + ": a name may not hold '-vs-' (the report's comparison files are named TEST-vs-AGAINST)");
        for (const std::string& o : ours)
            if (folded(n) == folded(o)) core::fail(flag + " " + n + ": the name is one of diff's own images (" + o + "); choose another");
        for (size_t k = 0; k < i; ++k)
            if (folded(tests[k].name) == folded(n))
                core::fail(flag + " " + n + ": the name is given twice (names are compared without case)");
    }
}

// Reads one external test image; its size must be the scene's (exit 2 naming the file).
Render readExternal(const ExternalTest& t, int width, int height) {
    Render r;
    r.name = t.name;
    r.renderer = "external";
    r.file = t.file;
    core::Image img = core::readImage(t.file);
    if (img.width != width || img.height != height)
        core::fail(t.file.string() + ": " + std::to_string(img.width) + " x " + std::to_string(img.height) +
                   " pixels, but the scene renders " + std::to_string(width) + " x " + std::to_string(height) +
                   " (render at the scene's size, or give diff --width/--height)");
    r.image = std::move(img);
    return r;
}

// `diff --shader NAME=FILE.glsl`: our rasterizer's phong mode with the user's lighting function.
Render renderWithShader(const core::Scene& scene, const ExternalTest& t, gl::Backend backend) {
    Render r;
    r.name = t.name;
    r.renderer = "raster";
    r.shading = core::ShadingMode::Phong;
    r.file = t.file;
    gl::RenderOptions o;
    o.shading = core::ShadingMode::Phong;
    o.backend = backend;
    o.shaderFile = t.file.string();
    o.shaderSource = core::readInputFile(t.file, "shader file");
    auto start = std::chrono::steady_clock::now();
    r.frame = gl::render(scene, o);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
}

// What the comparator reads of a render: the external file as it is, or all of our layers.
core::Image comparable(const Render& r) { return r.image ? *r.image : core::frameAllLayers(r.frame); }

cmp::Report compareRenders(const Render& ref, const Render& test, double highlightThreshold) {
    if (!ref.image && !test.image) return compareFrames(ref.frame, test.frame, ref.name, test.name, highlightThreshold);
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior;
    o.keepMaps = true;
    o.heatmapMetric = cmp::Metric::Flip;
    o.analysis.threshold = highlightThreshold;
    return cmp::compareImages(comparable(ref), comparable(test), ref.name, test.name, o);
}

// Each entry judged by the conditions whose scope names it; a scope that names no comparison is an
// error (exit 2), before any file is written.
void judgeEntries(DiffResult& result, const std::vector<cmp::Condition>& conditions) {
    std::vector<bool> used(conditions.size(), false);
    for (DiffEntry& e : result.entries) {
        std::vector<cmp::Condition> mine;
        for (size_t i = 0; i < conditions.size(); ++i) {
            const std::string& scope = conditions[i].scope;
            if (scope.empty() || scope == e.test || scope == entryBase(e)) {
                mine.push_back(conditions[i]);
                used[i] = true;
            }
        }
        e.judgement = cmp::judge(e.report, mine, entryBase(e));
        result.verdict = std::max(result.verdict, e.judgement.verdict);
    }
    for (size_t i = 0; i < conditions.size(); ++i)
        if (!used[i]) {
            std::string names;
            for (const DiffEntry& e : result.entries) names += (names.empty() ? "" : ", ") + entryBase(e);
            core::fail(std::string(conditions[i].fail ? "--fail-on" : "--warn-on") + " '" + conditions[i].text +
                       "': no comparison is called '" + conditions[i].scope + "' (this run has " + names +
                       ", or their test names)");
        }
}

} // namespace

DiffResult runDiff(const core::Scene& sceneIn, const std::string& sceneName, const DiffOptions& options) {
    core::Scene scene = sceneIn;
    if (options.width > 0 || options.height > 0)
        core::setImageSize(scene, options.width > 0 ? options.width : scene.width,
                           options.height > 0 ? options.height : scene.height);
    if (options.writeFiles) checkWritableFolder(options.out);
    {
        std::vector<ExternalTest> all = options.tests;
        all.insert(all.end(), options.shaders.begin(), options.shaders.end());
        checkExternalNames(all, options.tests.size());
    }
    bool progress = options.progress && core::Progress::enabled();

    if (options.writeFiles) {
        // Before anything else: no file the report may hold (with the rasterizer's images or the
        // ray caster's twins) may replace a file the scene was read from (a texture called
        // reference.png in the output folder), directly or through a link.
        std::vector<std::string> renderNames = {"reference", "ray-phong"}, comparisons = {"ray-phong-vs-reference"};
        for (const char* renderer : {"raster", "ray"})
            for (core::ShadingMode m : {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat}) {
                std::string t = std::string(renderer) + "-" + core::toString(m);
                renderNames.push_back(t);
                comparisons.push_back(t + "-vs-reference");
                comparisons.push_back(t + "-vs-ray-phong");
            }
        std::vector<fs::path> inputs = sceneIn.inputs;
        std::vector<ExternalTest> named = options.tests;
        named.insert(named.end(), options.shaders.begin(), options.shaders.end());
        for (const ExternalTest& t : named) {
            renderNames.push_back(t.name);
            comparisons.insert(comparisons.end(), {t.name + "-vs-reference", t.name + "-vs-ray-phong"});
            inputs.push_back(t.file);
        }
        for (const fs::path& f : reportFiles(options.out, renderNames, comparisons))
            core::checkNotOverwritingInput(f, inputs);
    }
    DiffResult result;
    result.scene = sceneName;
    result.inputs = sceneIn.inputs;
    result.width = scene.width;
    result.height = scene.height;
    result.objectNames = core::objectNames(scene);
    for (const core::Object& obj : scene.objects) result.referenceGeometry.push_back(rt::toString(rt::referenceGeometry(obj)));
    std::string why;
    try {
        result.rasterAvailable = gl::available(options.backend, &why, &result.glDriver);
    } catch (const core::Error& e) {
        result.rasterAvailable = false;
        why = e.what();
    }
    if (!result.rasterAvailable) {
        result.fallbackReason = why.empty() ? "no OpenGL 3.3 context could be made" : why;
        std::fprintf(stderr, "diff: no OpenGL context (%s): using the ray caster's phong/gouraud/flat twins\n",
                     result.fallbackReason.c_str());
    }

    // External images are read before any rendering, so that a bad one costs nothing.
    std::vector<Render> external;
    for (const ExternalTest& t : options.tests) external.push_back(readExternal(t, scene.width, scene.height));
    const std::string testRenderer = result.rasterAvailable ? "raster" : "ray";
    const core::ShadingMode modes[] = {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat};
    bool rayPhongExtra = options.againstRayPhong && result.rasterAvailable;
    size_t steps = 1 + (options.ownTests ? 3 : 0) + (rayPhongExtra ? 1 : 0);
    std::unique_ptr<core::Progress> bar;
    if (progress) bar = std::make_unique<core::Progress>("diff: rendering", steps);

    say(progress, "reference: ray exact, " + std::to_string(options.spp) + " spp");
    Render ref = renderOne(scene, "ray", core::ShadingMode::Exact, options.spp, options.backend, false);
    ref.name = "reference";
    result.renders.push_back(std::move(ref));
    if (bar) bar->advance();
    if (rayPhongExtra) {
        result.renders.push_back(renderOne(scene, "ray", core::ShadingMode::Phong, 1, options.backend, false));
        if (bar) bar->advance();
    }
    for (core::ShadingMode m : modes) {
        if (!options.ownTests) break;
        result.renders.push_back(renderOne(scene, testRenderer, m, 1, options.backend, false));
        if (bar) bar->advance();
    }
    for (const ExternalTest& t : options.shaders) {
        if (!result.rasterAvailable)
            core::failEnvironment("--shader " + t.name + ": a user shader needs an OpenGL 3.3 context (" +
                                  result.fallbackReason + ")");
        result.renders.push_back(renderWithShader(scene, t, options.backend));
    }
    for (Render& t : external) result.renders.push_back(std::move(t));
    if (bar) bar->finish();
    bar.reset();

    const Render& reference = result.renders.front();
    const Render* rayPhong = nullptr;
    for (const Render& r : result.renders)
        if (r.name == "ray-phong") rayPhong = &r;
    size_t compareSteps = 0;
    for (size_t i = 1; i < result.renders.size(); ++i)
        compareSteps += 1 + (rayPhong && &result.renders[i] != rayPhong ? 1 : 0);
    if (progress) bar = std::make_unique<core::Progress>("diff: comparing", compareSteps);
    for (size_t i = 1; i < result.renders.size(); ++i) {
        const Render& t = result.renders[i];
        for (const Render* against : {&reference, rayPhong}) {
            if (!against || against == &t) continue;
            DiffEntry e;
            e.test = t.name;
            e.against = against->name;
            e.report = compareRenders(*against, t, options.highlightThreshold);
            result.entries.push_back(std::move(e));
            if (bar) bar->advance();
        }
    }
    if (bar) bar->finish();
    bar.reset();
    judgeEntries(result, options.conditions);

    if (options.writeFiles) {
        writeDiffReport(result, options);
        result.html = options.out / "report.html";
        result.json = options.out / "report.json";
    }
    return result;
}

} // namespace pipeline
