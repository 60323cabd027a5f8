// The diff job: one scene, the ray-traced reference and the shading modes, compared and reported.
#include "pipeline/diff.h"

#include <algorithm>
#include <array>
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
            names.push_back(renderName(renderer, m));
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
Render renderWithShader(const core::Scene& scene, const ExternalTest& t, const std::string& source, gl::Backend backend) {
    Render r;
    r.name = t.name;
    r.renderer = "raster";
    r.shading = core::ShadingMode::Phong;
    r.file = t.file;
    gl::RenderOptions o;
    o.shading = core::ShadingMode::Phong;
    o.backend = backend;
    o.shaderFile = t.file.string();
    o.shaderSource = source;
    auto start = std::chrono::steady_clock::now();
    r.frame = gl::render(scene, o);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return r;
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

// The external tests' names (exit 2), before anything is read or rendered.
void checkExternalNames(const DiffOptions& options) {
    std::vector<ExternalTest> all = options.tests;
    all.insert(all.end(), options.shaders.begin(), options.shaders.end());
    checkExternalNames(all, options.tests.size());
}

// computeDiff after its checks.
DiffResult renderAndCompare(const core::Scene& scene, const std::string& sceneName, const DiffOptions& options) {
    bool progress = options.progress && core::Progress::enabled();
    DiffResult result;
    result.scene = sceneName;
    result.inputs = scene.inputs;
    result.width = scene.width;
    result.height = scene.height;
    result.objectNames = core::objectNames(scene);
    for (const core::Object& obj : scene.objects) result.referenceGeometry.push_back(rt::toString(rt::referenceGeometry(obj)));
    // The shaders' files are read (and a bad one refused, exit 2) before GL is tried; a user shader
    // has no ray twin: without GL the diff fails now, in one line, before any render.
    std::vector<std::string> shaderSources;
    for (const ExternalTest& t : options.shaders) shaderSources.push_back(gl::readUserShader(t.file.string()));
    const RasterChoice raster = chooseRaster(options.backend, false, "diff", options.shaders.empty());
    if (!raster.available && !options.shaders.empty())
        core::failEnvironment("--shader " + options.shaders.front().name + ": a user shader needs an OpenGL 3.3 context (" +
                              raster.fallbackReason + ")");
    result.rasterAvailable = raster.available;
    result.fallbackReason = raster.fallbackReason;
    result.glDriver = raster.glDriver;

    // External images are read before any rendering, so that a bad one costs nothing.
    std::vector<Render> external;
    for (const ExternalTest& t : options.tests) external.push_back(readExternal(t, scene.width, scene.height));
    ModesOptions modes;
    modes.spp = options.spp;
    modes.backend = options.backend;
    modes.raster = result.rasterAvailable;
    modes.againstRayPhong = options.againstRayPhong;
    if (!options.ownTests) modes.modes.clear();
    size_t steps = 1 + modes.modes.size() + (options.againstRayPhong && result.rasterAvailable ? 1 : 0);
    std::unique_ptr<core::Progress> bar;
    if (progress) bar = std::make_unique<core::Progress>("diff: rendering", steps);
    modes.bar = bar.get();

    say(progress, "reference: ray exact, " + std::to_string(options.spp) + " spp");
    result.renders = renderModes(scene, modes);
    for (size_t i = 0; i < options.shaders.size(); ++i)
        result.renders.push_back(renderWithShader(scene, options.shaders[i], shaderSources[i], options.backend));
    for (Render& t : external) result.renders.push_back(std::move(t));
    if (bar) bar->finish();
    bar.reset();

    const bool rayPhong = std::any_of(result.renders.begin(), result.renders.end(),
                                      [](const Render& r) { return r.name == "ray-phong"; });
    size_t compareSteps = 0;
    for (size_t i = 1; i < result.renders.size(); ++i)
        compareSteps += 1 + (rayPhong && result.renders[i].name != "ray-phong" ? 1 : 0);
    if (progress) bar = std::make_unique<core::Progress>("diff: comparing", compareSteps);
    // The reference's visible vertices, for the highlights of the per-vertex (Gouraud) tests.
    const std::vector<uint32_t> vertexCounts = visibleVertexCounts(scene, result.renders.front().frame);
    for (ModeComparison& c :
         compareModes(result.renders, modeCompareOptions(options.highlightThreshold, true), bar.get(), &vertexCounts)) {
        DiffEntry e;
        e.test = result.renders[c.test].name;
        e.against = result.renders[c.against].name;
        e.report = std::move(c.report);
        result.entries.push_back(std::move(e));
    }
    if (bar) bar->finish();
    bar.reset();
    judgeEntries(result, options.conditions);
    return result;
}

// A mesh's vertex positions, each once: a sphere's poles, the seam column of a sphere, torus or
// cylinder, and a flat-shaded mesh repeat them (the seam's to within rounding, 1e-16 apart), so
// positions on one grid cell of 1e-6 of the mesh's size (or of its distance from the origin, when
// that is larger) count once (the first kept).
std::vector<glm::vec3> distinctPositions(const core::Mesh& mesh) {
    const core::Bounds b = core::meshBounds(mesh);
    if (b.empty()) return {};
    const glm::vec3 far = glm::max(glm::abs(b.lo), glm::abs(b.hi));
    const double size = std::max({double(glm::length(b.hi - b.lo)), double(far.x), double(far.y), double(far.z)});
    const double cell = size > 0 ? 1e-6 * size : 1.0;
    std::vector<std::pair<std::array<long long, 3>, size_t>> keyed;
    keyed.reserve(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3& p = mesh.positions[i];
        keyed.push_back({{std::llround(p.x / cell), std::llround(p.y / cell), std::llround(p.z / cell)}, i});
    }
    std::sort(keyed.begin(), keyed.end());
    std::vector<glm::vec3> out;
    for (size_t k = 0; k < keyed.size(); ++k)
        if (k == 0 || keyed[k].first != keyed[k - 1].first) out.push_back(mesh.positions[keyed[k].second]);
    return out;
}

} // namespace

std::vector<uint32_t> visibleVertexCounts(const core::Scene& scene, const core::Frame& reference) {
    const int w = reference.width, h = reference.height;
    std::vector<uint32_t> counts(reference.pixelCount(), 0);
    SD_CHECK(reference.object.size() == counts.size() && reference.depth.size() == counts.size());
    // The rasterizer's own matrices (raster/src/renderer.cpp): the points it draws the vertices at.
    const glm::mat4 clipFromWorld = scene.camera.clipFromView(float(w) / float(h)) * scene.camera.viewFromWorld();
    for (size_t o = 0; o < scene.objects.size(); ++o) {
        for (const glm::vec3& p : distinctPositions(scene.objects[o].mesh)) {
            const glm::vec4 c = clipFromWorld * glm::vec4(p, 1.0f);
            if (!(c.w > 0)) continue; // behind the eye
            // Continuous pixel position, x right, y down (core::ndcFromPixel inverted).
            const double px = (double(c.x) / c.w + 1) * 0.5 * w, py = (1 - double(c.y) / c.w) * 0.5 * h;
            if (!(px >= 0 && px < w && py >= 0 && py < h)) continue;
            const size_t i = size_t(py) * size_t(w) + size_t(px);
            // c.w is the vertex's view depth (docs/shading-model.md: depth = w_clip).
            if (reference.object[i] != o + 1 || cmp::surfacesApart(c.w, reference.depth[i])) continue;
            ++counts[i];
        }
    }
    return counts;
}

DiffResult computeDiff(const core::Scene& scene, const std::string& sceneName, const DiffOptions& options) {
    checkExternalNames(options);
    return renderAndCompare(scene, sceneName, options);
}

DiffResult runDiff(const core::Scene& scene, const std::string& sceneName, const DiffOptions& options) {
    checkWritableFolder(options.out);
    checkExternalNames(options);
    {
        // Before anything else: no file the report may hold (with the rasterizer's images or the
        // ray caster's twins) may replace a file the scene was read from (a texture called
        // reference.png in the output folder), directly or through a link.
        std::vector<std::string> renderNames = {"reference", "ray-phong"}, comparisons = {"ray-phong-vs-reference"};
        for (const char* renderer : {"raster", "ray"})
            for (core::ShadingMode m : {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat}) {
                std::string t = renderName(renderer, m);
                renderNames.push_back(t);
                comparisons.push_back(t + "-vs-reference");
                comparisons.push_back(t + "-vs-ray-phong");
            }
        std::vector<fs::path> inputs = scene.inputs;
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
    DiffResult result = renderAndCompare(scene, sceneName, options);
    writeDiffReport(result, options);
    result.html = options.out / "report.html";
    result.json = options.out / "report.json";
    return result;
}

} // namespace pipeline
