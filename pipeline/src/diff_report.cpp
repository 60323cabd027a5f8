// The diff job's report: the stdout summary, report.json, report.html and the images and maps.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image_metadata.h"
#include "core/output_file.h"
#include "diff_files.h"
#include "pipeline/diff.h"

namespace pipeline {
namespace fs = std::filesystem;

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
    }
    for (const std::string& c : comparisons)
        for (const char* suffix : {"-flip.png", "-signed.png", "-specular-lost.png", "-diffuse-lost.png"})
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
