// The diff job's report: the stdout summary, report.json, report.html and the images and maps.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <glm/gtc/packing.hpp>
#include <nlohmann/json.hpp>

#include "cmp/maps.h"
#include "core/error.h"
#include "core/image_metadata.h"
#include "core/output_file.h"
#include "diff_files.h"
#include "pipeline/diff.h"
#include "pipeline/render_modes.h"
#include "report_text.h"

namespace pipeline {
namespace fs = std::filesystem;
using report::fmt;
using report::htmlEscape;

std::string entryBase(const DiffEntry& e) { return e.test + "-vs-" + e.against; }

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
        files.push_back(dir / (r + ".data.js"));
    }
    for (const std::string& c : comparisons)
        for (const char* suffix : {"-flip.png", "-signed.png", "-specular-lost.png", "-diffuse-lost.png", ".data.js"})
            files.push_back(dir / (c + suffix));
    return files;
}

namespace {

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
bool meshAgainstAnalytic(const DiffResult& result, const DiffEntry& e) {
    bool analytic = false;
    for (const std::string& g : result.referenceGeometry) analytic = analytic || g.rfind("analytic", 0) == 0;
    return e.against == "reference" && analytic;
}

std::string interiorMeaning(const DiffResult& result, const DiffEntry& e) {
    if (meshAgainstAnalytic(result, e))
        return "the mesh and the analytic surface differ there (a coarse tessellation), or a hole; against "
               "ray-phong, the same mesh, this count must be 0";
    return "both images trace the same geometry, so this is a hole";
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
    // One line per meaning, not per comparison: the table's `interior` column holds the counts.
    for (const bool analytic : {false, true}) {
        std::vector<const DiffEntry*> named;
        for (const DiffEntry& e : result.entries)
            if (e.report.coverage.interior > 0 && meshAgainstAnalytic(result, e) == analytic) named.push_back(&e);
        if (named.empty()) continue;
        out << "WARNING: interior coverage pixels in " << named.size() << " comparison" << (named.size() == 1 ? "" : "s")
            << " (";
        for (size_t i = 0; i < named.size(); ++i)
            out << (i ? ", " : "") << named[i]->test << " against " << named[i]->against;
        out << "; another object or a farther surface away from any outline): " << interiorMeaning(result, *named[0])
            << "\n";
    }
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

namespace {

// The planes the inspector shows for one render: colour (unless `derived`: colourFromLayers) and
// the four component layers (RGB), depth and object id; an external image has its colour only (linear).
std::vector<report::Plane> renderPlanes(const Render& r, bool derived) {
    std::vector<report::Plane> planes;
    const char* rgb[3] = {"R", "G", "B"};
    if (r.image) {
        const core::Image& src = *r.image;
        for (int c = 0; c < 3; ++c) {
            int ch = src.channelIndex(rgb[c]);
            if (ch < 0) ch = src.channels.empty() ? -1 : 0;
            report::Plane p{std::string("color.") + rgb[c], std::vector<float>(size_t(src.width) * size_t(src.height)), false};
            for (int y = 0; y < src.height; ++y)
                for (int x = 0; x < src.width; ++x) {
                    float v = ch < 0 ? 0.0f : src.at(x, y, ch);
                    p.values[size_t(y) * size_t(src.width) + size_t(x)] = src.linear ? v : core::srgbToLinear(v);
                }
            planes.push_back(std::move(p));
        }
        return planes;
    }
    return report::framePlanes(r.frame, derived);
}

float luminance(const cmp::RgbImage& im, size_t i) {
    return 0.2126f * im.r[i] + 0.7152f * im.g[i] + 0.0722f * im.b[i];
}

// Signed luminance difference test - reference, as cmp::signedMap draws it.
std::vector<float> signedDifference(const cmp::Report& r) {
    std::vector<float> d(r.refRgb.pixelCount());
    for (size_t i = 0; i < d.size(); ++i) d[i] = luminance(r.testRgb, i) - luminance(r.refRgb, i);
    return d;
}

float maxAbs(const std::vector<float>& v) {
    float m = 0;
    for (float x : v)
        if (std::isfinite(x)) m = std::max(m, std::fabs(x));
    return m;
}

// Pairs by interest: against the reference before against ray-phong; Gouraud, flat, Phong, then the rest.
int interest(const DiffEntry& e) {
    int mode = e.test.find("gouraud") != std::string::npos ? 0
             : e.test.find("flat") != std::string::npos    ? 1
             : e.test.find("phong") != std::string::npos   ? 2
                                                           : 3;
    return (e.against == "reference" ? 0 : 10) + mode;
}

std::string percent(double v) { return std::isfinite(v) ? fmt("%.1f%%", 100 * v) : "an untrusted (NaN) share"; }

// A highlight's caption from the mesh vertices inside it ("" when they were not counted: tests whose
// shading is not per vertex); `brief` for a ring with no room for the whole caption.
std::string vertexCaption(const cmp::Highlight& hl, bool brief = false) {
    if (hl.vertices < 0) return "";
    if (hl.vertices == 0) return brief ? "no vertex" : "no vertex inside this highlight";
    return std::to_string(hl.vertices) + (hl.vertices == 1 ? " vertex" : " vertices") + (brief ? "" : " inside");
}

// What the vertex counts say about the missed highlights (Gouraud): "" when they were not counted.
std::string missedVertexClause(const cmp::LayerAnalysis& an) {
    int missed = 0, empty = 0;
    for (const cmp::Highlight& hl : an.highlights) {
        if (!hl.missed) continue;
        if (hl.vertices < 0) return "";
        ++missed;
        empty += hl.vertices == 0 ? 1 : 0;
    }
    if (missed == 0) return "";
    if (empty == missed)
        return missed == 1 ? "; no vertex lies inside it" : missed == 2 ? "; no vertex lies inside either" : "; no vertex lies inside any of them";
    if (empty == 0) return missed == 1 ? "; mesh vertices lie inside it" : "; mesh vertices lie inside each of them";
    return "; no vertex lies inside " + std::to_string(empty) + " of them";
}

// One sentence from the numbers of one comparison (what its interior coverage pixels mean is said
// once, above the pairs: writeDiffReport).
std::string sentence(const DiffEntry& e) {
    const cmp::Report& r = e.report;
    std::string s = "<b>" + htmlEscape(e.test) + "</b> against " + htmlEscape(e.against) + ": ";
    if (!r.specular) s += "no specular layer to compare";
    else if (r.specular->noHighlight) s += "the reference has no specular highlight";
    else {
        const double loss = r.specular->loss;
        s += (loss >= 0 ? "loses " + percent(loss) : "adds " + percent(-loss)) + " of the specular energy over the reference's " +
             std::to_string(r.specular->highlights.size()) + " highlight" + (r.specular->highlights.size() == 1 ? "" : "s");
        s += r.specular->highlightsMissed ? " and misses " + std::to_string(r.specular->highlightsMissed) + " of them" +
                                                missedVertexClause(*r.specular)
                                          : " and finds every one";
    }
    if (r.diffuse && !r.diffuse->noHighlight && std::isfinite(r.diffuse->loss) && std::fabs(r.diffuse->loss) >= 0.001)
        s += "; diffuse " + std::string(r.diffuse->loss >= 0 ? "loss " : "gain ") + percent(std::fabs(r.diffuse->loss));
    if (r.metrics.flip) s += "; FLIP " + fmt("%.4f", *r.metrics.flip);
    if (r.metrics.psnr) s += ", PSNR " + (std::isinf(*r.metrics.psnr) ? std::string("inf") : fmt("%.1f", *r.metrics.psnr)) + " dB";
    if (r.coverage.interior)
        s += "; <span class=\"note\">" + std::to_string(r.coverage.interior) + " interior coverage pixels</span>";
    return s + ".";
}

std::string anchor(const std::string& base) {
    std::string a = "pair-";
    for (char c : base) a += std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
    return a;
}

const char* kGlossary =
    "<dl class=\"glossary\">\n"
    "<dt>mae, rmse (lower is better)</dt><dd>Mean absolute and root-mean-square difference of linear RGB over the "
    "mask; 0 is identical.</dd>\n"
    "<dt>psnr, dB (higher is better)</dt><dd>Peak signal-to-noise ratio, 10 log10(1 / mse); inf is identical.</dd>\n"
    "<dt>max_abs (lower is better)</dt><dd>The largest absolute difference of one channel at one pixel.</dd>\n"
    "<dt>ssim (higher is better, 1 = identical)</dt><dd>Structural similarity of luminance, 11x11 Gaussian windows, "
    "over the whole image (its windows cross the mask's edges), so a pair equal over the mask can score below 1.</dd>\n"
    "<dt>flip (lower is better, 0..1)</dt><dd>NVIDIA's perceptual FLIP error, mean over the mask of a map filtered over "
    "the whole image (edges outside the mask reach into it); the FLIP map shows it per pixel.</dd>\n"
    "<dt>specular loss, diffuse loss (0 is best; positive: energy lost, negative: added)</dt><dd>1 - test energy / "
    "reference energy of that layer's luminance, summed over the reference's highlight pixels.</dd>\n"
    "<dt>highlights missed (lower is better)</dt><dd>Connected highlights of the reference whose test peak is below half "
    "the reference's peak. In the pictures a green ring is a highlight found, a red ring one missed.</dd>\n"
    "<dt>coverage mismatch, interior (0 is best)</dt><dd>Coverage mismatch: pixels where the two images see different "
    "objects. Interior: pixels away from any outline where they see another object (a hole) or the same object's "
    "surface more than 2% farther (its far side), so it can exceed the mismatch. Interior must be 0 where both images "
    "trace the same geometry; against an analytic reference a coarse mesh gives some by design.</dd>\n"
    "<dt>pixels (a count, not a score)</dt><dd>How many pixels the mask holds: the metrics above are taken over "
    "these.</dd>\n"
    "<dt>mask</dt><dd>mae, rmse, psnr, max_abs, flip's mean and the losses are taken over the interior mask: pixels where both images see the same object, minus "
    "a 1-pixel band around every change of object, so silhouettes a pixel apart do not count as shading error.</dd>\n"
    "</dl>\n";

} // namespace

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
    const int w = result.width, hh = result.height;
    nlohmann::ordered_json renders = nlohmann::ordered_json::array();
    std::map<std::string, glm::vec3> derivedColour; // renders whose colour the page sums from the layers: their background
    for (const Render& r : result.renders) {
        if (r.image) {
            writeExternalImages(r, dir);
        } else {
            core::writeFrame(r.frame, dir / (r.name + ".png"));
            core::writeFrame(r.frame, dir / (r.name + ".exr"), std::nullopt, result.objectNames);
        }
        glm::vec3 background(0);
        const bool derived = !r.image && report::colourFromLayers(r.frame, background);
        if (derived) derivedColour[r.name] = background;
        report::writePlanes(dir / (r.name + ".data.js"), r.name, w, hh, renderPlanes(r, derived));
        renders.push_back({{"name", r.name},
                           {"renderer", r.renderer},
                           {"shading", core::toString(r.shading)},
                           {"seconds", r.seconds},
                           {"png", r.name + ".png"},
                           {"exr", r.name + ".exr"}});
        if (r.image) renders.back()["shading"] = nullptr; // unknown: made elsewhere
        if (!r.file.empty()) renders.back()["file"] = r.file.string(); // the image or the shader
    }
    // One scale per kind of map across every pair, so a colour means the same value on every map.
    float signedScale = 0, specularScale = 0, diffuseScale = 0;
    for (const DiffEntry& e : result.entries) {
        signedScale = std::max(signedScale, maxAbs(signedDifference(e.report)));
        if (e.report.specular) specularScale = std::max(specularScale, maxAbs(e.report.specular->lostEnergy));
        if (e.report.diffuse) diffuseScale = std::max(diffuseScale, maxAbs(e.report.diffuse->lostEnergy));
    }
    // A map of zeros keeps a scale of 1 (a positive one: the map's own maximum would be 0).
    for (float* s : {&signedScale, &specularScale, &diffuseScale})
        if (!(*s > 0)) *s = 1;
    nlohmann::ordered_json comparisons = nlohmann::ordered_json::array();
    for (size_t k = 0; k < result.entries.size(); ++k) {
        DiffEntry& e = result.entries[k];
        std::string base = entryBase(e);
        e.heatmapFile = base + "-flip.png";
        e.signedFile = base + "-signed.png";
        cmp::writeHeatmap(e.report, dir / e.heatmapFile);
        core::writeImage(cmp::signedMap(e.report.refRgb, e.report.testRgb, signedScale, "linear lum."), dir / e.signedFile);
        // The page's data for the pair: the FLIP map and the mask; the signed and lost-energy maps it
        // computes from the two renders' layers it already holds (as cmp::signedMap and analyzeLayer do).
        // FLIP with 7 mantissa bits (to 0.4% of its value, a perceptual score): a third smaller.
        std::vector<report::Plane> planes = {{"flip", e.report.errorMap, false, 7}};
        if (e.report.maskUsed.keep.size() == size_t(w) * size_t(hh))
            planes.push_back({"mask", std::vector<float>(e.report.maskUsed.keep.begin(), e.report.maskUsed.keep.end()), true});
        if (e.report.specular) {
            e.specularLossFile = base + "-specular-lost.png";
            core::writeImage(cmp::heatmap(e.report.specular->lostEnergy, w, hh, specularScale, "specular lost", "linear lum."),
                             dir / e.specularLossFile);
        }
        if (e.report.diffuse) {
            e.diffuseLossFile = base + "-diffuse-lost.png";
            core::writeImage(cmp::heatmap(e.report.diffuse->lostEnergy, w, hh, diffuseScale, "diffuse lost", "linear lum."),
                             dir / e.diffuseLossFile);
        }
        planes.erase(std::remove_if(planes.begin(), planes.end(),
                                    [&](const report::Plane& p) { return p.values.size() != size_t(w) * size_t(hh); }),
                     planes.end());
        report::writePlanes(dir / (base + ".data.js"), base, w, hh, planes);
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

    std::vector<const DiffEntry*> ordered;
    for (const DiffEntry& e : result.entries) ordered.push_back(&e);
    std::stable_sort(ordered.begin(), ordered.end(), [](const DiffEntry* a, const DiffEntry* b) { return interest(*a) < interest(*b); });

    // Per object, where the scene has several: each test against the reference compared on each
    // object's pixels alone (cmp::compareEachObject, as `compare --per-object`: the highlights are
    // relative to that object's own maximum), without SSIM and FLIP (a whole-image pass each).
    std::vector<std::pair<const DiffEntry*, cmp::Report>> objectRows;
    const Render* referenceRender = nullptr;
    for (const Render& r : result.renders)
        if (r.name == "reference" && !r.image) referenceRender = &r;
    // Each object is a whole-image comparison: up to kMaxObjectRows objects, or a scene of
    // thousands would take minutes and gigabytes here; the page says where the rest are.
    constexpr size_t kMaxObjectRows = 64;
    const bool tooManyObjects = result.objectNames.size() > kMaxObjectRows;
    if (result.objectNames.size() > 1 && !tooManyObjects && referenceRender) {
        cmp::CompareOptions o = modeCompareOptions(options.highlightThreshold, false);
        o.metrics = {cmp::Metric::Mae, cmp::Metric::Rmse, cmp::Metric::Psnr, cmp::Metric::MaxAbs};
        o.objectNames = result.objectNames;
        const core::Image refImage = core::frameAllLayers(referenceRender->frame);
        for (const DiffEntry* e : ordered) {
            if (e->against != "reference") continue;
            for (const Render& t : result.renders)
                if (t.name == e->test && !t.image)
                    for (cmp::Report& r : cmp::compareEachObject(refImage, core::frameAllLayers(t.frame), "reference", t.name, o))
                        objectRows.emplace_back(e, std::move(r));
        }
    }

    // The inspector's views: every render, then every map of every pair, in the page's order. A
    // render is drawn from its PNG until the exposure changes; the signed and lost-energy maps are
    // computed in the page from the two renders ("test", "against") and the pair's mask.
    nlohmann::ordered_json sources = nlohmann::ordered_json::object(), views = nlohmann::ordered_json::array();
    for (const Render& r : result.renders) {
        sources[r.name] = r.name + ".data.js";
        views.push_back({{"id", r.name}, {"label", r.name}, {"kind", "render"}, {"source", r.name}, {"png", r.name + ".png"}});
        if (auto d = derivedColour.find(r.name); d != derivedColour.end())
            views.back()["background"] = {d->second.x, d->second.y, d->second.z};
    }
    for (const DiffEntry* e : ordered) {
        const std::string base = entryBase(*e);
        sources[base] = base + ".data.js";
        auto mapView = [&](const char* plane, const std::string& label, const char* colormap, double scale) {
            views.push_back({{"id", base + ":" + plane}, {"label", base + ": " + label}, {"kind", "map"}, {"source", base},
                             {"test", e->test}, {"against", e->against}, {"plane", plane}, {"colormap", colormap},
                             {"scale", scale}});
        };
        mapView("flip", "FLIP", "magma", 1.0);
        mapView("signed", "signed luminance", "signed", signedScale);
        if (e->report.specular) mapView("specular_lost", "specular lost", "magma", specularScale);
        if (e->report.diffuse) mapView("diffuse_lost", "diffuse lost", "magma", diffuseScale);
    }
    nlohmann::ordered_json meta = {{"width", w}, {"height", hh}, {"objects", result.objectNames},
                                   {"sources", sources}, {"views", views},
                                   {"initial", ordered.empty() ? std::string("reference") : ordered.front()->test}};

    // The HTML report: plain HTML, CSS and JavaScript, images and data scripts beside it, offline.
    std::ostringstream h;
    auto img = [&](const std::string& file, const std::string& caption, const std::string& inspect,
                   const std::string& inspectA = "", const std::string& extra = "") {
        h << "<figure";
        if (!inspect.empty()) h << " data-inspect=\"" << htmlEscape(inspect) << "\"";
        if (!inspectA.empty()) h << " data-inspect-a=\"" << htmlEscape(inspectA) << "\"";
        h << "><img src=\"" << htmlEscape(file) << "\" alt=\"" << htmlEscape(caption) << "\" loading=\"lazy\" decoding=\"async\">"
          << extra << "<figcaption>" << htmlEscape(caption) << "</figcaption></figure>\n";
    };
    auto bar = [&](const char* ramp, const std::string& lo, const std::string& hi, const std::string& unit) {
        h << "<div class=\"bar\">" << htmlEscape(lo) << " <span class=\"ramp " << ramp << "\"></span> " << htmlEscape(hi)
          << " " << htmlEscape(unit) << "</div>\n";
    };
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>shadediff diff: "
      << htmlEscape(result.scene) << "</title>\n" << report::themeStyle() << "</head><body>\n";
    h << "<h1>shadediff diff</h1>\n<p>Scene <code>" << htmlEscape(result.scene) << "</code>, " << w << " x " << hh
      << " pixels. Reference: the ray caster, <code>exact</code> shading. Tests: "
      << (result.rasterAvailable ? "the OpenGL rasterizer." : "the ray caster's twins of the raster modes.") << "</p>\n";
    h << "<section id=\"summary\" class=\"summary\"><h2>Summary</h2>\n<ul>\n";
    for (const DiffEntry* e : ordered)
        if (e->against == "reference") h << "<li>" << sentence(*e) << "</li>\n";
    h << "</ul>\n<p>Verdict: <b>"
      << (result.verdict == cmp::Verdict::None ? "not judged (no --fail-on/--warn-on condition)" : cmp::toString(result.verdict))
      << "</b>.</p></section>\n";
    // What interior coverage pixels are and when they are expected, said once; then one line per
    // comparison that has them. Against the analytic reference a coarse mesh gives them by design:
    // a note pointing to the comparison of the same mesh, where they must be 0; two renders of one
    // geometry: an alarm.
    const bool anyInterior = std::any_of(result.entries.begin(), result.entries.end(),
                                         [](const DiffEntry& e) { return e.report.coverage.interior > 0; });
    if (anyInterior)
        h << "<p class=\"note\">Interior coverage pixels: one image sees another object or a farther surface where "
             "the other shows no outline nearby, which silhouette sampling cannot explain. Against the analytic "
             "reference they are expected of a coarse mesh (the mesh and the true surface differ there by more than "
             "the 2% depth gap): a note, and the comparison against ray-phong, which traces the same mesh, is where "
             "the count must be 0. Between two renders of one geometry they are a hole: an alarm.</p>\n";
    for (const DiffEntry& e : result.entries) {
        const cmp::CoverageSplit& c = e.report.coverage;
        if (c.interior == 0) continue;
        const bool expected = meshAgainstAnalytic(result, e);
        h << "<p class=\"" << (expected ? "note interior" : "alarm interior") << "\">" << htmlEscape(e.test) << " against "
          << htmlEscape(e.against) << ": " << c.interior << " interior coverage pixels";
        if (c.interiorDepth) h << " (" << c.interiorDepth << " of them a farther surface of the same object)";
        if (expected) {
            for (const DiffEntry& other : result.entries)
                if (other.test == e.test && other.against == "ray-phong")
                    h << "; <a href=\"#" << anchor(entryBase(other)) << "\">" << htmlEscape(other.test)
                      << " against ray-phong</a>: " << other.report.coverage.interior;
        } else {
            h << ": " << htmlEscape(interiorMeaning(result, e));
        }
        h << ". First at pixel (x, y), from the image's top-left corner:";
        for (size_t k = 0; k < c.examples.size() && k < 3; ++k)
            h << (k ? "; " : " ") << "(" << c.examples[k].x << ", " << c.examples[k].y << ")";
        h << ".</p>\n";
    }
    if (!result.rasterAvailable)
        h << "<p class=\"note\">No OpenGL context could be made (" << htmlEscape(result.fallbackReason)
          << "): the phong, gouraud and flat images come from the ray caster.</p>\n";
    h << "<nav class=\"toc\" id=\"toc\"><b>Contents</b><ol><li><a href=\"#summary\">Summary</a></li>"
         "<li><a href=\"#metrics\">Metrics</a></li><li><a href=\"#glossary\">What the metrics mean</a></li>";
    if (!objectRows.empty() || tooManyObjects) h << "<li><a href=\"#objects\">Per object</a></li>";
    h << "<li><a href=\"#inspector\">Inspector</a></li>";
    for (const DiffEntry* e : ordered)
        h << "<li><a href=\"#" << anchor(entryBase(*e)) << "\">" << htmlEscape(e->test) << " against "
          << htmlEscape(e->against) << "</a></li>";
    h << "<li><a href=\"#images\">All images</a></li></ol></nav>\n";

    h << "<h2 id=\"metrics\">Metrics</h2>\n<div class=\"scroll\"><table><tr><th>test</th><th>against</th><th>mae &darr;</th><th>rmse &darr;</th>"
         "<th>psnr (dB) &uarr;</th><th>max_abs &darr;</th><th>ssim &uarr;</th><th>flip &darr;</th><th>specular loss &rarr;0</th>"
         "<th>diffuse loss &rarr;0</th><th>highlights missed &darr;</th><th>coverage mismatch &rarr;0</th><th>interior &rarr;0</th>"
         "<th>pixels (count)</th></tr>\n";
    for (const DiffEntry* ep : ordered) {
        const DiffEntry& e = *ep;
        const cmp::Metrics& m = e.report.metrics;
        h << "<tr><td><a href=\"#" << anchor(entryBase(e)) << "\">" << htmlEscape(e.test) << "</a></td><td class=\"l\">"
          << htmlEscape(e.against) << "</td><td>"
          << metricText(m.mae, "%.5f") << "</td><td>" << metricText(m.rmse, "%.5f") << "</td><td>"
          << metricText(m.psnr, "%.2f", true) << "</td><td>" << metricText(m.maxAbs, "%.4f") << "</td><td>"
          << metricText(m.ssim, "%.4f") << "</td><td>" << metricText(m.flip, "%.4f") << "</td><td>"
          << (e.report.specular ? fmt("%.4f", e.report.specular->loss) : "-") << "</td><td>"
          << (e.report.diffuse ? fmt("%.4f", e.report.diffuse->loss) : "-") << "</td><td>"
          << (e.report.specular ? std::to_string(e.report.specular->highlightsMissed) + " of " +
                                      std::to_string(e.report.specular->highlights.size())
                                : "-")
          << "</td><td>" << (e.report.coverage.fromObjectIds ? std::to_string(e.report.coverageMismatch) : "-")
          << "</td><td"
          << (!e.report.coverage.interior        ? ">"
              : meshAgainstAnalytic(result, e) ? " class=\"note\" title=\"a mesh against the analytic surface: see the note above\">"
                                               : " class=\"alarm\" title=\"a hole: both images trace the same geometry\">")
          << (e.report.coverage.fromObjectIds ? std::to_string(e.report.coverage.interior) : "-") << "</td><td>"
          << m.pixels << "</td></tr>\n";
    }
    h << "</table></div>\n<p class=\"dim\">&darr; lower is better, &uarr; higher is better, &rarr;0: 0 is best (a loss below 0 is "
         "energy added); pixels is a count, not a score. Highlights: reference luminance "
         "&ge; " << options.highlightThreshold << " of its maximum in that layer.</p>\n";
    h << "<h3 id=\"glossary\">What the metrics mean</h3>\n" << kGlossary;
    h << "<p>Reference geometry:";
    for (size_t i = 0; i < result.referenceGeometry.size(); ++i)
        h << (i ? ", " : " ") << "object " << i + 1 << " "
          << htmlEscape(i < result.objectNames.size() && !result.objectNames[i].empty() ? result.objectNames[i] + " " : "")
          << "(" << htmlEscape(result.referenceGeometry[i]) << ")";
    h << " (a mesh's <code>exact</code> is per-pixel Phong on its interpolated normals).</p>\n";
    if (result.rasterAvailable) h << "<p class=\"dim\">GL driver: <code>" << htmlEscape(result.glDriver) << "</code></p>\n";

    if (tooManyObjects)
        h << "<h2 id=\"objects\">Per object</h2>\n<p>The scene has " << result.objectNames.size()
          << " objects: per-object rows are written for up to " << kMaxObjectRows
          << " (each is a comparison of the whole image). <code>shadediff compare --per-object --mask interior "
             "reference.exr TEST.exr</code> gives them all.</p>\n";
    if (!objectRows.empty()) {
        h << "<h2 id=\"objects\">Per object</h2>\n<p class=\"dim\">Each test against the reference on one object's "
             "pixels of the interior mask (as <code>shadediff compare --per-object</code>); its highlights are those of "
             "that object, relative to its own maximum.</p>\n<div class=\"scroll\"><table><tr><th>test</th><th>object</th>"
             "<th>mae &darr;</th><th>rmse &darr;</th><th>psnr (dB) &uarr;</th><th>max_abs &darr;</th>"
             "<th>specular loss &rarr;0</th><th>diffuse loss &rarr;0</th><th>highlights missed &darr;</th>"
             "<th>pixels (count)</th></tr>\n";
        for (const auto& [e, r] : objectRows) {
            const uint32_t id = r.objects.empty() ? 0 : r.objects[0];
            const std::string name = id >= 1 && id <= result.objectNames.size() && !result.objectNames[id - 1].empty()
                                         ? result.objectNames[id - 1] + " (id " + std::to_string(id) + ")"
                                         : "object " + std::to_string(id);
            const cmp::Metrics& m = r.metrics;
            h << "<tr><td><a href=\"#" << anchor(entryBase(*e)) << "\">" << htmlEscape(e->test) << "</a></td><td class=\"l\">"
              << htmlEscape(name) << "</td><td>" << metricText(m.mae, "%.5f") << "</td><td>" << metricText(m.rmse, "%.5f")
              << "</td><td>" << metricText(m.psnr, "%.2f", true) << "</td><td>" << metricText(m.maxAbs, "%.4f") << "</td><td>"
              << (r.specular ? fmt("%.4f", r.specular->loss) : "-") << "</td><td>"
              << (r.diffuse ? fmt("%.4f", r.diffuse->loss) : "-") << "</td><td>"
              << (r.specular ? std::to_string(r.specular->highlightsMissed) + " of " + std::to_string(r.specular->highlights.size())
                             : "-")
              << "</td><td>" << m.pixels << "</td></tr>\n";
        }
        h << "</table></div>\n";
    }
    h << report::inspectorPanel(
         "<p class=\"dim\">Values are linear, as in the EXR files, " + report::halfFloatPrecisionHtml() + " A colour that is the sum of the four layers "
         "(checked at every pixel when this report was written) is summed here from them. FLIP values are kept to 0.4%; "
         "the signed and lost-energy maps are computed here from the two renders' layers. "
         "Maps use the fixed scales of the colour bars below. Clicking any picture opens it here.</p>");

    for (const DiffEntry* ep : ordered) {
        const DiffEntry& e = *ep;
        const std::string base = entryBase(e);
        h << "<h2 id=\"" << anchor(base) << "\">" << htmlEscape(e.test) << " against " << htmlEscape(e.against) << "</h2>\n";
        h << "<p>" << sentence(e) << "</p>\n<div class=\"row\">\n";
        // The test image with the reference's highlights ringed: green found, red missed; for a
        // per-vertex test each ring captioned with the mesh vertices inside it.
        std::string marks;
        const bool counted = e.report.specular && !e.report.specular->highlights.empty() &&
                             e.report.specular->highlights.front().vertices >= 0;
        if (e.report.specular && !e.report.specular->highlights.empty()) {
            marks = "<svg viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(hh) + "\" preserveAspectRatio=\"none\">";
            // Captions about 11 screen pixels high: the pictures are shown at most 400 pixels wide.
            const double font = 11.0 * w / std::min(w, 400);
            size_t k = 0;
            for (const cmp::Highlight& hl : e.report.specular->highlights) {
                if (++k > 20) break;
                const double r = std::max(3.0, std::sqrt(double(hl.area) / 3.14159265358979) + 2);
                const double cx = hl.centroidX + 0.5, cy = hl.centroidY + 0.5;
                const std::string caption = vertexCaption(hl);
                marks += "<circle cx=\"" + fmt("%.1f", cx) + "\" cy=\"" + fmt("%.1f", cy) +
                         "\" r=\"" + fmt("%.1f", r) + "\" fill=\"none\" stroke-width=\"" + fmt("%.2f", std::max(1.0, w / 400.0)) +
                         "\" class=\"" + (hl.missed ? "missed" : "found") + "\"><title>highlight " + std::to_string(k) +
                         (hl.missed ? ": missed" : ": found") + ", " + fmt("%.1f%%", 100 * hl.energyLost) + " energy lost" +
                         (caption.empty() ? "" : ", " + caption) + "</title></circle>";
                // The caption centred under the ring (over it when there is no room below), moved
                // sideways to stay in the picture; the brief one ("no vertex") where the whole one is
                // wider than the picture (about 0.55 em a letter).
                if (!caption.empty()) {
                    const std::string text = 0.55 * font * double(caption.size()) <= w ? caption : vertexCaption(hl, true);
                    const double half = 0.275 * font * double(text.size());
                    const double tx = std::max(half, std::min(cx, w - half));
                    const double below = cy + r + font, ty = below <= hh - 0.2 * font ? below : std::max(font, cy - r - 0.3 * font);
                    marks += "<text class=\"caption\" x=\"" + fmt("%.1f", tx) + "\" y=\"" + fmt("%.1f", ty) +
                             "\" font-size=\"" + fmt("%.1f", font) + "\" text-anchor=\"middle\">" + text + "</text>";
                }
            }
            marks += "</svg>";
        }
        for (const Render& r : result.renders) {
            if (r.name != e.against && r.name != e.test) continue;
            h << "<figure data-inspect=\"" << htmlEscape(r.name) << "\"><div class=\"marked\"><img src=\""
              << htmlEscape(r.name + ".png") << "\" alt=\"" << htmlEscape(r.name) << "\" width=\"" << std::min(w, 400)
              << "\" loading=\"lazy\" decoding=\"async\">" << marks << "</div><figcaption>" << htmlEscape(r.name)
              << (marks.empty() ? "" : ": rings mark the reference's highlights, green found, red missed")
              << (counted ? "; each says how many mesh vertices lie inside it" : "") << "</figcaption></figure>\n";
        }
        h << "</div>\n<div class=\"row\">\n";
        img(e.heatmapFile, "FLIP error (0..1)", base + ":flip", e.against);
        img(e.signedFile, "signed luminance difference (blue: test darker, orange: brighter)", base + ":signed", e.against);
        if (!e.specularLossFile.empty()) img(e.specularLossFile, "lost specular energy", base + ":specular_lost", e.against);
        if (!e.diffuseLossFile.empty()) img(e.diffuseLossFile, "lost diffuse energy", base + ":diffuse_lost", e.against);
        h << "</div>\n";
        bar("magma", "0", "1", "FLIP (unitless, perceptual)");
        bar("signed", fmt("%.3g", -signedScale), fmt("+%.3g", signedScale), "linear luminance, test - reference (same scale on every pair)");
        if (e.report.specular) bar("magma", "0", fmt("%.3g", specularScale), "linear specular luminance lost (same scale on every pair)");
        if (e.report.diffuse) bar("magma", "0", fmt("%.3g", diffuseScale), "linear diffuse luminance lost (same scale on every pair)");
        if (e.report.specular && !e.report.specular->highlights.empty()) {
            h << "<table><tr><th>highlight</th><th>centroid x</th><th>centroid y</th><th>area (px)</th>"
                 "<th>reference peak</th><th>test peak</th><th>energy lost</th><th>missed</th>"
              << (counted ? "<th>vertices inside</th>" : "") << "</tr>\n";
            size_t k = 0;
            for (const cmp::Highlight& hl : e.report.specular->highlights) {
                if (++k > 20) break;
                h << "<tr><td>" << k << "</td><td>" << fmt("%.1f", hl.centroidX) << "</td><td>"
                  << fmt("%.1f", hl.centroidY) << "</td><td>" << hl.area << "</td><td>" << fmt("%.4f", hl.refPeak)
                  << "</td><td>" << fmt("%.4f", hl.testPeak) << "</td><td>" << fmt("%.1f%%", 100 * hl.energyLost)
                  << "</td><td>" << (hl.missed ? "yes" : "no") << "</td>"
                  << (counted ? "<td>" + std::to_string(hl.vertices) + "</td>" : "") << "</tr>\n";
            }
            h << "</table>\n";
        }
        for (const std::string& note : e.report.notes) // the interior coverage note is above the pairs
            if (!e.report.coverage.interior || note != cmp::interiorCoverageNote(e.report.coverage))
                h << "<p class=\"note\">" << htmlEscape(note) << "</p>\n";
    }
    h << "<h2 id=\"images\">All images</h2>\n<div class=\"row\">\n";
    for (const Render& r : result.renders)
        img(r.name + ".png",
            r.image ? r.name + " (external: " + r.file.string() + ")"
                    : r.name + " (" + r.renderer + " " + core::toString(r.shading) + ", " + fmt("%.2f s", r.seconds) + ")",
            r.name);
    h << "</div>\n<p>Machine-readable: <a href=\"report.json\">report.json</a>. Every image has an EXR with all AOV "
         "layers beside it.</p>\n";
    // Inside <script>, no '<' may stay: "</script>" would end it and "<!--<script" bend the parser
    // (both valid in an OBJ file name).
    h << report::inspectorScript() << "<script>SD.init(" << report::jsonForScript(meta.dump()) << ");</script>\n</body></html>\n";
    writeText(dir / "report.html", h.str());
    report.commit();
}

} // namespace pipeline
