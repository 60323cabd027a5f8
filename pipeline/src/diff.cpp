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

// Before rendering, nothing created: an existing file is a mistake on the command line (exit 2),
// a folder that cannot be made or written an environment problem (exit 3). No probe file is
// written: the report is staged and put in place by one OutputTransaction (writeDiffReport).
void checkWritableFolder(const fs::path& dir) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        core::fail(dir.string() + ": --out names an existing file, not a folder");
    core::checkOutputFolder(dir);
}

// Every file a report with these renders and comparisons ("test-vs-against") may hold.
std::vector<fs::path> reportFiles(const fs::path& dir, const std::vector<std::string>& renders,
                                  const std::vector<std::string>& comparisons) {
    std::vector<fs::path> files = {dir / "report.json", dir / "report.html"};
    for (const std::string& r : renders) {
        files.push_back(dir / (r + ".png"));
        files.push_back(dir / (r + ".exr"));
    }
    for (const std::string& c : comparisons)
        for (const char* suffix : {"-flip.png", "-signed.png", "-specular-lost.png", "-diffuse-lost.png"})
            files.push_back(dir / (c + suffix));
    return files;
}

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

// The report's pictures of an external image: FILE.exr as read, FILE.png its colour in sRGB.
void writeExternalImages(const Render& r, const fs::path& dir) {
    const core::Image& src = *r.image;
    core::writeImage(src, dir / (r.name + ".exr"));
    core::Image png;
    png.width = src.width;
    png.height = src.height;
    png.channels = {"R", "G", "B"};
    png.pixels.resize(size_t(src.width) * size_t(src.height) * 3);
    int ch[3];
    const char* names[3] = {"R", "G", "B"};
    for (int c = 0; c < 3; ++c) {
        ch[c] = src.channelIndex(names[c]);
        if (ch[c] < 0) ch[c] = src.channels.empty() ? -1 : 0; // a grey image: its one channel
    }
    for (int y = 0; y < src.height; ++y)
        for (int x = 0; x < src.width; ++x)
            for (int c = 0; c < 3; ++c) {
                float v = ch[c] < 0 ? 0.0f : src.at(x, y, ch[c]);
                if (src.linear) v = core::linearToSrgb(v);
                png.pixels[(size_t(y) * size_t(src.width) + size_t(x)) * 3 + size_t(c)] = v;
            }
    core::writeImage(png, dir / (r.name + ".png"));
}

} // namespace

namespace {

std::string entryBase(const DiffEntry& e) { return e.test + "-vs-" + e.against; }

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

namespace {

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

std::string metricText(const std::optional<double>& v, const char* f, bool psnr = false) {
    if (!v) return "-";
    if (psnr && std::isinf(*v)) return "inf";
    return fmt(f, *v);
}

std::string pad(std::string s, size_t n) {
    if (s.size() < n) s.resize(n, ' ');
    return s + " ";
}

// What interior coverage pixels mean for one comparison: against the analytic reference a coarse
// mesh differs from the true surface by more than the 2% depth gap, so only a comparison of two
// renders of the same geometry (against ray-phong, or a reference of meshes only) proves a hole.
std::string interiorMeaning(const DiffResult& result, const DiffEntry& e) {
    bool analytic = false;
    for (const std::string& g : result.referenceGeometry) analytic = analytic || g.rfind("analytic", 0) == 0;
    if (e.against == "reference" && analytic)
        return "the mesh and the analytic surface differ there (a coarse tessellation), or a hole; against "
               "ray-phong, the same mesh, this count must be 0";
    return "both images trace the same geometry, so this is a hole";
}

std::string htmlEscape(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '&': out += "&amp;"; break;
        case '"': out += "&quot;"; break;
        default: out += c;
        }
    }
    return out;
}

void writeText(const fs::path& file, const std::string& text) { core::writeTextFile(file, text); }

} // namespace

std::string diffSummary(const DiffResult& result) {
    std::ostringstream out;
    out << "scene " << result.scene << ", " << result.width << " x " << result.height << ", tests by "
        << (result.rasterAvailable ? "the rasterizer (" + result.glDriver + ")"
                                   : "the ray caster (no GL context: " + result.fallbackReason + ")")
        << "\n";
    out << pad("test", 15) << pad("against", 10) << pad("mae", 9) << pad("rmse", 9) << pad("psnr", 7)
        << pad("max_abs", 8) << pad("ssim", 7) << pad("flip", 7) << pad("spec_loss", 9) << pad("diff_loss", 9)
        << pad("missed", 6) << pad("cov_mismatch", 12) << "interior\n";
    for (const DiffEntry& e : result.entries) {
        const cmp::Metrics& m = e.report.metrics;
        out << pad(e.test, 15) << pad(e.against, 10) << pad(metricText(m.mae, "%.5f"), 9)
            << pad(metricText(m.rmse, "%.5f"), 9) << pad(metricText(m.psnr, "%.2f", true), 7)
            << pad(metricText(m.maxAbs, "%.4f"), 8) << pad(metricText(m.ssim, "%.4f"), 7)
            << pad(metricText(m.flip, "%.4f"), 7)
            << pad(e.report.specular ? fmt("%.4f", e.report.specular->loss) : "-", 9)
            << pad(e.report.diffuse ? fmt("%.4f", e.report.diffuse->loss) : "-", 9)
            << pad(e.report.specular ? std::to_string(e.report.specular->highlightsMissed) : "-", 6)
            << pad(e.report.coverage.fromObjectIds ? std::to_string(e.report.coverageMismatch) : "-", 12)
            << (e.report.coverage.fromObjectIds ? std::to_string(e.report.coverage.interior) : "-") << "\n";
    }
    for (const DiffEntry& e : result.entries)
        if (e.report.coverage.interior > 0)
            out << "WARNING: " << e.test << " against " << e.against << ": " << e.report.coverage.interior
                << " interior coverage pixels (another object or a farther surface away from any outline: "
                << interiorMeaning(result, e) << ")\n";
    out << "reference geometry:";
    for (size_t i = 0; i < result.referenceGeometry.size(); ++i)
        out << (i ? ", " : " ") << "object " << i + 1 << " " << result.referenceGeometry[i];
    out << "\n";
    for (const DiffEntry& e : result.entries)
        for (const cmp::ConditionResult& r : e.judgement.results)
            out << (r.condition.fail ? "fail-on " : "warn-on ") << entryBase(e) << ": " << r.condition.text << ": "
                << r.condition.name() << " = " << (std::isnan(r.value) ? std::string("nan (untrusted: fails)") : fmt("%.6g", r.value))
                << (r.triggered ? (r.condition.fail ? "  FAILED" : "  WARNED") : "  ok") << "\n";
    out << (result.verdict == cmp::Verdict::None ? "NOT JUDGED (no --fail-on/--warn-on condition)"
                                                 : cmp::toString(result.verdict))
        << "\n";
    return out.str();
}

void writeDiffReport(const DiffResult& resultIn, const DiffOptions& options) {
    const fs::path& dir = options.out;
    checkWritableFolder(dir);
    // Every file lands together: a new folder appears complete (staged as a hidden sibling, then
    // renamed), an existing one gets all files renamed in at the end; an error, an out-of-memory
    // or a signal before that leaves what was there.
    core::OutputTransaction report(dir);
    // Before anything is written: no report file may replace a file the scene was read from (a
    // texture called reference.png in the output folder).
    std::vector<std::string> renderNames, entryNames;
    for (const Render& r : resultIn.renders) renderNames.push_back(r.name);
    for (const DiffEntry& e : resultIn.entries) entryNames.push_back(entryBase(e));
    for (const fs::path& p : reportFiles(dir, renderNames, entryNames)) core::checkNotOverwritingInput(p, resultIn.inputs);
    DiffResult result = resultIn; // entries get their file names
    nlohmann::ordered_json renders = nlohmann::ordered_json::array();
    for (const Render& r : result.renders) {
        if (r.image) {
            writeExternalImages(r, dir);
        } else {
            core::writeFrame(r.frame, dir / (r.name + ".png"));
            core::writeFrame(r.frame, dir / (r.name + ".exr"), std::nullopt, result.objectNames);
        }
        renders.push_back({{"name", r.name},
                           {"renderer", r.renderer},
                           {"shading", core::toString(r.shading)},
                           {"seconds", r.seconds},
                           {"png", r.name + ".png"},
                           {"exr", r.name + ".exr"}});
        if (r.image) renders.back()["shading"] = nullptr; // unknown: made elsewhere
        if (!r.file.empty()) renders.back()["file"] = r.file.string(); // the image or the shader
    }
    nlohmann::ordered_json comparisons = nlohmann::ordered_json::array();
    for (DiffEntry& e : result.entries) {
        std::string base = entryBase(e);
        e.heatmapFile = base + "-flip.png";
        e.signedFile = base + "-signed.png";
        cmp::writeHeatmap(e.report, dir / e.heatmapFile);
        cmp::writeSignedMap(e.report, dir / e.signedFile);
        if (e.report.specular) {
            e.specularLossFile = base + "-specular-lost.png";
            cmp::writeLostEnergyMap(*e.report.specular, dir / e.specularLossFile);
        }
        if (e.report.diffuse) {
            e.diffuseLossFile = base + "-diffuse-lost.png";
            cmp::writeLostEnergyMap(*e.report.diffuse, dir / e.diffuseLossFile);
        }
        nlohmann::ordered_json j = nlohmann::ordered_json::parse(cmp::toJson(e.report, &e.judgement));
        j["files"] = {{"heatmap", e.heatmapFile}, {"signed", e.signedFile},
                      {"specular_lost", e.specularLossFile}, {"diffuse_lost", e.diffuseLossFile}};
        comparisons.push_back(j);
    }
    nlohmann::ordered_json doc = {{"scene", result.scene},
                          {"width", result.width},
                          {"height", result.height},
                          {"raster_available", result.rasterAvailable},
                          {"gl_driver", result.glDriver},
                          {"fallback_reason", result.fallbackReason},
                          {"reference_geometry", result.referenceGeometry},
                          {"renders", renders},
                          {"comparisons", comparisons},
                          {"verdict", result.verdict == cmp::Verdict::None ? "NOT_JUDGED" : cmp::toString(result.verdict)}};
    writeText(dir / "report.json", doc.dump(2) + "\n");

    // The HTML report: plain HTML and CSS, images beside it, readable offline.
    std::ostringstream h;
    auto img = [&](const std::string& file, int w, int hgt, const std::string& caption) {
        h << "<figure><img src=\"" << htmlEscape(file) << "\"";
        if (w > 0) h << " width=\"" << w << "\" height=\"" << hgt << "\"";
        h << " alt=\"" << htmlEscape(caption) << "\"><figcaption>" << htmlEscape(caption) << "</figcaption></figure>\n";
    };
    int w = result.width, hh = result.height;
    int shown = std::min(w, 400);
    int shownH = int(double(hh) * shown / std::max(w, 1));
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>shadediff diff: "
      << htmlEscape(result.scene) << "</title>\n<style>body{font-family:sans-serif;background:#181818;color:#ddd;"
      << "margin:2em}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #555;padding:3px 8px;"
      << "text-align:right}th{background:#303030}td:first-child,td:nth-child(2){text-align:left}figure{display:"
      << "inline-block;margin:4px;vertical-align:top}figcaption{font-size:12px;text-align:center}"
      << "img{image-rendering:pixelated;background:#000}.note{color:#fc6}.alarm{background:#700;color:#fff;"
      << "padding:8px;font-weight:bold}</style></head><body>\n";
    h << "<h1>shadediff diff</h1>\n<p>Scene <code>" << htmlEscape(result.scene) << "</code>, " << w << " x " << hh
      << " pixels. Reference: the ray caster, <code>exact</code> shading. Tests: "
      << (result.rasterAvailable ? "the OpenGL rasterizer." : "the ray caster's twins of the raster modes.") << "</p>\n";
    if (result.rasterAvailable) h << "<p>GL driver: <code>" << htmlEscape(result.glDriver) << "</code></p>\n";
    h << "<p>Reference geometry:";
    for (size_t i = 0; i < result.referenceGeometry.size(); ++i)
        h << (i ? ", " : " ") << "object " << i + 1 << " " << htmlEscape(result.referenceGeometry[i]);
    h << " (a mesh's <code>exact</code> is per-pixel Phong on its interpolated normals).</p>\n";
    for (const DiffEntry& e : result.entries) {
        const cmp::CoverageSplit& c = e.report.coverage;
        if (c.interior == 0) continue;
        h << "<p class=\"alarm\">" << htmlEscape(e.test) << " against " << htmlEscape(e.against) << ": "
          << c.interior << " interior coverage pixels";
        if (c.interiorDepth) h << " (" << c.interiorDepth << " of them a farther surface of the same object)";
        h << ": one image sees another object or a farther surface where the other shows no outline nearby; "
             "silhouette sampling cannot explain them: " << htmlEscape(interiorMeaning(result, e)) << ". First at";
        for (size_t k = 0; k < c.examples.size() && k < 3; ++k)
            h << (k ? "; " : " ") << "(" << c.examples[k].x << ", " << c.examples[k].y << ")";
        h << ".</p>\n";
    }
    if (!result.rasterAvailable)
        h << "<p class=\"note\">No OpenGL context could be made (" << htmlEscape(result.fallbackReason)
          << "): the phong, gouraud and flat images come from the ray caster.</p>\n";
    h << "<p>Metrics over the interior mask (pixels where both images see the same object, minus a 1-pixel band "
         "around every change of object); <code>coverage mismatch</code> counts the pixels whose object differs, "
         "<code>interior</code> the mismatched pixels (another object, or the same one more than 2% farther) away "
         "from the silhouette band, which should be 0. "
         "Specular/diffuse loss: 1 - (test energy / reference energy) over the reference's highlight pixels "
         "(luminance &ge; "
      << options.highlightThreshold << " of its maximum).</p>\n";
    h << "<h2>Images</h2>\n";
    for (const Render& r : result.renders)
        img(r.name + ".png", shown, shownH,
            r.image ? r.name + " (external: " + r.file.string() + ")"
                    : r.name + " (" + r.renderer + " " + core::toString(r.shading) + ", " + fmt("%.2f s", r.seconds) + ")");
    h << "<h2>Metrics</h2>\n<table><tr><th>test</th><th>against</th><th>mae</th><th>rmse</th><th>psnr (dB)</th>"
         "<th>max_abs</th><th>ssim</th><th>flip</th><th>specular loss</th><th>diffuse loss</th>"
         "<th>highlights missed</th><th>coverage mismatch</th><th>interior</th><th>pixels</th></tr>\n";
    for (const DiffEntry& e : result.entries) {
        const cmp::Metrics& m = e.report.metrics;
        h << "<tr><td>" << htmlEscape(e.test) << "</td><td>" << htmlEscape(e.against) << "</td><td>"
          << metricText(m.mae, "%.5f") << "</td><td>" << metricText(m.rmse, "%.5f") << "</td><td>"
          << metricText(m.psnr, "%.2f", true) << "</td><td>" << metricText(m.maxAbs, "%.4f") << "</td><td>"
          << metricText(m.ssim, "%.4f") << "</td><td>" << metricText(m.flip, "%.4f") << "</td><td>"
          << (e.report.specular ? fmt("%.4f", e.report.specular->loss) : "-") << "</td><td>"
          << (e.report.diffuse ? fmt("%.4f", e.report.diffuse->loss) : "-") << "</td><td>"
          << (e.report.specular ? std::to_string(e.report.specular->highlightsMissed) + " of " +
                                      std::to_string(e.report.specular->highlights.size())
                                : "-")
          << "</td><td>" << (e.report.coverage.fromObjectIds ? std::to_string(e.report.coverageMismatch) : "-")
          << "</td><td" << (e.report.coverage.interior ? " class=\"alarm\">" : ">")
          << (e.report.coverage.fromObjectIds ? std::to_string(e.report.coverage.interior) : "-") << "</td><td>"
          << m.pixels << "</td></tr>\n";
    }
    h << "</table>\n";
    for (const DiffEntry& e : result.entries) {
        h << "<h2>" << htmlEscape(e.test) << " against " << htmlEscape(e.against) << "</h2>\n";
        img(e.heatmapFile, 0, 0, "FLIP error");
        img(e.signedFile, 0, 0, "signed luminance difference (blue: test darker, orange: brighter)");
        if (!e.specularLossFile.empty()) img(e.specularLossFile, 0, 0, "lost specular energy");
        if (!e.diffuseLossFile.empty()) img(e.diffuseLossFile, 0, 0, "lost diffuse energy");
        if (e.report.specular && !e.report.specular->highlights.empty()) {
            h << "<table><tr><th>highlight</th><th>centroid x</th><th>centroid y</th><th>area (px)</th>"
                 "<th>reference peak</th><th>test peak</th><th>energy lost</th><th>missed</th></tr>\n";
            size_t k = 0;
            for (const cmp::Highlight& hl : e.report.specular->highlights) {
                if (++k > 20) break;
                h << "<tr><td>" << k << "</td><td>" << fmt("%.1f", hl.centroidX) << "</td><td>"
                  << fmt("%.1f", hl.centroidY) << "</td><td>" << hl.area << "</td><td>" << fmt("%.4f", hl.refPeak)
                  << "</td><td>" << fmt("%.4f", hl.testPeak) << "</td><td>" << fmt("%.1f%%", 100 * hl.energyLost)
                  << "</td><td>" << (hl.missed ? "yes" : "no") << "</td></tr>\n";
            }
            h << "</table>\n";
        }
        for (const std::string& note : e.report.notes) h << "<p class=\"note\">" << htmlEscape(note) << "</p>\n";
    }
    h << "<p>Machine-readable: <a href=\"report.json\">report.json</a>. Every image has an EXR with all AOV "
         "layers beside it.</p>\n</body></html>\n";
    writeText(dir / "report.html", h.str());
    report.commit();
}

} // namespace pipeline
