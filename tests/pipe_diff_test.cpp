// The diff job on the project's scenes: where Gouraud loses the highlight, Phong keeps it, and the
// rasterizer's Phong matches the ray caster's. Needs an OpenGL 3.3 context (Mesa llvmpipe via EGL).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "cmp/compare.h"
#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "pipeline/bench.h"
#include "pipeline/diff.h"

namespace fs = std::filesystem;

namespace {

const pipeline::DiffEntry& entry(const pipeline::DiffResult& r, const std::string& test, const std::string& against) {
    for (const auto& e : r.entries)
        if (e.test == test && e.against == against) return e;
    ADD_FAILURE() << "no comparison " << test << " vs " << against;
    static pipeline::DiffEntry none;
    return none;
}

pipeline::DiffResult diffScene(const std::string& name, int w, int h) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / name);
    core::setImageSize(scene, w, h);
    pipeline::DiffOptions o;
    o.progress = false;
    pipeline::DiffResult r = pipeline::computeDiff(scene, name, o);
    EXPECT_TRUE(r.rasterAvailable) << "no OpenGL 3.3 context (Mesa llvmpipe via EGL is enough): " << r.fallbackReason;
    return r;
}

} // namespace

TEST(PipeDiff, SpotOnPlaneGouraudLosesThePhongKeeps) {
    // No vertex of the two-triangle plane is inside the cone: Gouraud interpolates no spot at all.
    auto r = diffScene("spot-on-plane.json", 240, 180);
    const auto& gouraud = entry(r, "raster-gouraud", "reference");
    const auto& phong = entry(r, "raster-phong", "reference");
    ASSERT_TRUE(gouraud.report.specular && gouraud.report.diffuse);
    ASSERT_TRUE(phong.report.specular && phong.report.diffuse);
    EXPECT_GT(gouraud.report.specular->loss, 0.9);
    EXPECT_GT(gouraud.report.diffuse->loss, 0.9);
    EXPECT_GE(gouraud.report.specular->highlightsMissed, 1);
    EXPECT_LT(std::fabs(phong.report.specular->loss), 0.01);
    EXPECT_LT(std::fabs(phong.report.diffuse->loss), 0.01);
    EXPECT_EQ(phong.report.specular->highlightsMissed, 0);
    EXPECT_GT(*gouraud.report.metrics.flip, 10 * *phong.report.metrics.flip);
}

TEST(PipeDiff, ShininessGouraudLossGrowsWithTheExponent) {
    // Five spheres left to right with shininess 1, 4, 16, 64, 256: each one's highlight is one
    // connected component; order them by centroid x.
    auto r = diffScene("shininess.json", 400, 120);
    const auto& gouraud = entry(r, "raster-gouraud", "reference");
    ASSERT_TRUE(gouraud.report.specular);
    auto hs = gouraud.report.specular->highlights;
    ASSERT_EQ(hs.size(), 5u);
    std::sort(hs.begin(), hs.end(), [](const cmp::Highlight& a, const cmp::Highlight& b) { return a.centroidX < b.centroidX; });
    for (size_t i = 1; i < hs.size(); ++i) {
        EXPECT_GT(hs[i].energyLost, hs[i - 1].energyLost) << "sphere " << i;
        EXPECT_LT(hs[i].area, hs[i - 1].area) << "the highlight shrinks as the exponent grows";
    }
    EXPECT_GT(hs.back().energyLost, 0.3);
    EXPECT_LT(hs.front().energyLost, 0.05);
}

// One shiny sphere of `segments` x `rings` at 96 x 96 whose highlight is centred at longitude and
// latitude 22.5 degrees, midway between the vertices of an 8 x 4 tessellation (45 degrees apart).
core::Scene highlightSphere(int segments, int rings) {
    // The light reflected about the normal n = (sin 22.5 cos 22.5, sin 22.5, cos^2 22.5) reaches the
    // eye on +z: l = 2 (n . z) n - z; the light travels along -l.
    const double a = 22.5 * 3.14159265358979 / 180;
    const double nx = std::cos(a) * std::sin(a), ny = std::sin(a), nz = std::cos(a) * std::cos(a);
    const double lx = 2 * nz * nx, ly = 2 * nz * ny, lz = 2 * nz * nz - 1;
    const std::string text =
        R"({"image": {"width": 96, "height": 96}, "camera": {"eye": [0, 0, 4], "target": [0, 0, 0], "fovy": 40},
            "materials": {"shiny": {"diffuse": [0.3, 0.3, 0.3], "specular": [0.8, 0.8, 0.8], "shininess": 64}},
            "lights": [{"type": "ambient", "color": [0.1, 0.1, 0.1]},
                       {"type": "distant", "direction": [)" +
        std::to_string(-lx) + ", " + std::to_string(-ly) + ", " + std::to_string(-lz) +
        R"(], "color": [1, 1, 1]}],
            "objects": [{"shape": "sphere", "radius": 1, "segments": )" +
        std::to_string(segments) + R"(, "rings": )" + std::to_string(rings) + R"(, "material": "shiny"}]})";
    return core::loadSceneFromText(text, "sphere.json", fs::temp_directory_path());
}

TEST(PipeDiff, GouraudHighlightsCountTheVisibleVerticesInsideThem) {
    for (int fine = 0; fine < 2; ++fine) {
        core::Scene scene = fine ? highlightSphere(128, 64) : highlightSphere(8, 4);
        pipeline::DiffOptions o;
        o.progress = false;
        pipeline::DiffResult r = pipeline::computeDiff(scene, "sphere.json", o);
        ASSERT_TRUE(r.rasterAvailable) << "no OpenGL 3.3 context (Mesa llvmpipe via EGL is enough): " << r.fallbackReason;

        // The visible vertices: every distinct position facing the eye clearly (cosine > 0.5, where
        // the depth within half a pixel stays inside the 2% gap) is counted, none facing away (those
        // project onto the sphere's own pixels at another depth).
        const std::vector<uint32_t> counts = pipeline::visibleVertexCounts(scene, r.renders.front().frame);
        std::vector<glm::vec3> points = scene.objects[0].mesh.positions.toVector();
        std::sort(points.begin(), points.end(), [](const glm::vec3& p, const glm::vec3& q) {
            return p.x != q.x ? p.x < q.x : p.y != q.y ? p.y < q.y : p.z < q.z;
        });
        points.erase(std::unique(points.begin(), points.end()), points.end());
        size_t facing = 0, clearly = 0;
        for (const glm::vec3& p : points) {
            const double c = glm::dot(glm::normalize(p), glm::normalize(scene.camera.eye - p));
            facing += c > 0 ? 1 : 0;
            clearly += c > 0.5 ? 1 : 0;
        }
        size_t total = 0;
        for (uint32_t c : counts) total += c;
        EXPECT_GE(total, clearly) << "fine " << fine;
        EXPECT_LE(total, facing) << "fine " << fine;
        EXPECT_GT(clearly, 0u);

        const auto& gouraud = entry(r, "raster-gouraud", "reference");
        ASSERT_TRUE(gouraud.report.specular);
        ASSERT_FALSE(gouraud.report.specular->highlights.empty());
        const cmp::Highlight& h = gouraud.report.specular->highlights.front();
        if (fine) {
            EXPECT_GT(h.vertices, 0) << "a 128 x 64 sphere has vertices inside its highlight";
            EXPECT_LE(h.vertices, (long long)(2 * h.area)) << "at most a vertex or two a pixel at this density";
        } else {
            EXPECT_EQ(h.vertices, 0) << "the highlight lies between the 8 x 4 sphere's vertices";
            EXPECT_TRUE(h.missed) << "so Gouraud, interpolating from the vertices, misses it";
        }
        // The same counts against ray-phong; tests not shaded per vertex get none (unknown).
        const auto& rayPhong = entry(r, "raster-gouraud", "ray-phong");
        ASSERT_TRUE(rayPhong.report.specular && !rayPhong.report.specular->highlights.empty());
        EXPECT_GE(rayPhong.report.specular->highlights.front().vertices, 0);
        for (const char* test : {"raster-phong", "raster-flat"}) {
            const auto& other = entry(r, test, "reference");
            ASSERT_TRUE(other.report.specular);
            for (const cmp::Highlight& hl : other.report.specular->highlights) EXPECT_EQ(hl.vertices, -1) << test;
        }
    }
}

TEST(PipeDiff, RasterPhongMatchesRayPhong) {
    // Same mesh, same barycentrics, same model: equal up to float rounding, coverage aside.
    for (const char* name : {"default.json", "shininess.json"}) {
        auto r = diffScene(name, 200, 150);
        const auto& e = entry(r, "raster-phong", "ray-phong");
        EXPECT_LT(*e.report.metrics.maxAbs, 1e-3) << name;
        EXPECT_GT(*e.report.metrics.psnr, 80.0) << name;
        EXPECT_GT(*e.report.metrics.ssim, 0.9999) << name;
        EXPECT_LT(e.report.coverageMismatch, size_t(200 * 150 / 500)) << name; // silhouette pixels only
        const auto& g = entry(r, "raster-gouraud", "ray-phong");
        EXPECT_GT(*g.report.metrics.rmse, 10 * *e.report.metrics.rmse) << name; // the agreement is not trivial
    }
}

TEST(PipeDiff, WritesTheReportFiles) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "spot-on-plane.json");
    pipeline::DiffOptions o;
    std::string dirName = "pipe_diff_";
    dirName += std::to_string(::getpid());
    o.out = fs::temp_directory_path() / dirName;
    core::setImageSize(scene, 64, 48);
    o.progress = false;
    fs::remove_all(o.out);
    pipeline::DiffResult r = pipeline::runDiff(scene, "spot-on-plane.json", o);
    for (const char* f : {"report.html", "report.json", "reference.png", "reference.exr", "raster-gouraud.png",
                          "raster-gouraud-vs-reference-flip.png", "raster-gouraud-vs-reference-signed.png",
                          "raster-gouraud-vs-reference-specular-lost.png"})
        EXPECT_TRUE(fs::is_regular_file(o.out / f)) << f;
    std::ifstream in(o.out / "report.json");
    nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["comparisons"].size(), r.entries.size());
    EXPECT_EQ(j["comparisons"][0]["mask"], "interior");
    // No vertex of the plane's two triangles is inside the spot: Gouraud's highlight says so, in
    // report.json, on its ring and in the summary; Phong's highlights carry no count.
    for (const auto& c : j["comparisons"]) {
        if (c["reference"] != "reference") continue;
        ASSERT_FALSE(c["specular"]["highlights"].empty()) << c["test"];
        const auto& first = c["specular"]["highlights"][0];
        if (c["test"] == "raster-gouraud") EXPECT_EQ(first.value("vertices", -1), 0);
        else EXPECT_FALSE(first.contains("vertices")) << c["test"];
    }
    const std::string html = core::readInputFile(o.out / "report.html", "report");
    EXPECT_NE(html.find("energy lost, no vertex inside this highlight</title>"), std::string::npos);
    EXPECT_NE(html.find("\">no vertex</text>"), std::string::npos) << "the ring's caption, brief on a 64-pixel picture";
    EXPECT_NE(html.find("misses 1 of them; no vertex lies inside it"), std::string::npos);
    std::string table = pipeline::diffSummary(r);
    EXPECT_NE(table.find("raster-gouraud"), std::string::npos);
    fs::remove_all(o.out);
}

// A sphere of 6 x 3 quads against the analytic sphere: every test against the reference has interior
// coverage pixels. The report says once what they are and that a coarse mesh gives them (not in each
// summary sentence, table cell, note paragraph and pair section), and lists each comparison once.
TEST(PipeDiff, TheReportExplainsInteriorCoverageOnce) {
    const fs::path dir = fs::temp_directory_path() / ("pipe_diff_interior_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::string text = core::readInputFile(fs::path(SHADEDIFF_SCENES) / "default.json", "scene");
    const std::string fine = "\"segments\": 16, \"rings\": 8", coarse = "\"segments\": 6, \"rings\": 3";
    ASSERT_NE(text.find(fine), std::string::npos) << "scenes/default.json's sphere changed";
    text.replace(text.find(fine), fine.size(), coarse);
    std::ofstream(dir / "coarse.json") << text;
    core::Scene scene = core::loadScene(dir / "coarse.json");
    core::setImageSize(scene, 48, 36);
    pipeline::DiffOptions o;
    o.out = dir / "report";
    o.progress = false;
    pipeline::DiffResult r = pipeline::runDiff(scene, "coarse.json", o);
    const std::string html = core::readInputFile(o.out / "report.html", "report");
    auto count = [&](const std::string& what) {
        size_t n = 0;
        for (size_t at = html.find(what); at != std::string::npos; at = html.find(what, at + 1)) ++n;
        return n;
    };
    size_t againstReference = 0;
    for (const auto& e : r.entries) {
        if (e.against != "reference") continue;
        EXPECT_GT(e.report.coverage.interior, 0u) << e.test;
        ++againstReference;
        EXPECT_EQ(count(">" + e.test + " against reference: " + std::to_string(e.report.coverage.interior) +
                        " interior coverage pixels"), 1u) << e.test;
        EXPECT_EQ(count(cmp::interiorCoverageNote(e.report.coverage)), 0u) << e.test << ": compare's note repeats it";
    }
    EXPECT_EQ(againstReference, 4u);
    EXPECT_EQ(count("<p class=\"note interior\">"), againstReference);
    EXPECT_EQ(count("expected of a coarse mesh"), 1u);
    EXPECT_EQ(count("silhouette sampling cannot explain"), 1u);
    // The terminal says it once too: one line for the four comparisons (the counts are the table's).
    const std::string summary = pipeline::diffSummary(r);
    size_t lines = 0;
    for (size_t at = summary.find("WARNING:"); at != std::string::npos; at = summary.find("WARNING:", at + 1)) ++lines;
    EXPECT_EQ(lines, 1u) << summary;
    EXPECT_NE(summary.find("WARNING: interior coverage pixels in 4 comparisons ("), std::string::npos) << summary;
    EXPECT_EQ(summary.find("a coarse tessellation"), summary.rfind("a coarse tessellation")) << summary;
    fs::remove_all(dir);
}

TEST(PipeDiff, UnwritableOutputIsAnEnvironmentError) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "spot-on-plane.json");
    pipeline::DiffOptions o;
    o.out = "/proc/shadediff-cannot-write-here";
    core::setImageSize(scene, 16, 16);
    try {
        pipeline::runDiff(scene, "spot-on-plane.json", o);
        FAIL() << "no error";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitEnvironment) << e.what();
    }
}

TEST(PipeDiff, FallsBackToTheRayTwinsWithoutGl) {
    // GLFW needs an X display; without DISPLAY no context can be made and diff says so.
    const char* display = std::getenv("DISPLAY");
    std::string saved = display ? display : "";
    ::unsetenv("DISPLAY");
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "spot-on-plane.json");
    core::setImageSize(scene, 48, 36);
    pipeline::DiffOptions o;
    o.progress = false;
    o.backend = gl::Backend::Glfw;
    pipeline::DiffResult r = pipeline::computeDiff(scene, "spot-on-plane.json", o);
    if (display) ::setenv("DISPLAY", saved.c_str(), 1);
    EXPECT_FALSE(r.rasterAvailable);
    EXPECT_FALSE(r.fallbackReason.empty());
    const auto& g = entry(r, "ray-gouraud", "reference");
    ASSERT_TRUE(g.report.specular);
    EXPECT_GT(g.report.specular->loss, 0.9); // the ray caster's Gouraud twin loses the spot too
    ASSERT_FALSE(g.report.specular->highlights.empty());
    EXPECT_EQ(g.report.specular->highlights.front().vertices, 0) << "the twin is per vertex too: its highlights are counted";
    EXPECT_NE(pipeline::diffSummary(r).find("no GL context"), std::string::npos);
}

TEST(PipeDiff, ADiffAndAOneJobBenchMeasureTheSame) {
    // One render-and-compare core (pipeline/render_modes.h): the bench job's rows carry the very
    // numbers diff reports for the same scene, size and renderer, mode by mode, against the exact
    // reference and against the ray caster's phong. Run with GL and with the ray caster's twins.
    const fs::path file = fs::path(SHADEDIFF_SCENES) / "spot-on-plane.json";
    pipeline::BenchJob job;
    job.id = "same-0";
    job.sweep = "same";
    job.sceneText = core::readInputFile(file, "scene file");
    job.sceneFile = file;
    job.width = 48;
    job.height = 36;
    for (bool raster : {true, false}) {
        SCOPED_TRACE(raster ? "raster" : "ray twins");
        core::Scene scene = core::loadScene(file);
        core::setImageSize(scene, job.width, job.height);
        pipeline::DiffOptions o;
        o.progress = false;
        if (!raster) o.backend = gl::Backend::Glfw;
        const char* display = std::getenv("DISPLAY");
        const std::string saved = display ? display : "";
        if (!raster) ::unsetenv("DISPLAY"); // GLFW without a display: no context, the twins
        const pipeline::DiffResult d = pipeline::computeDiff(scene, file.string(), o);
        if (display) ::setenv("DISPLAY", saved.c_str(), 1);
        ASSERT_EQ(d.rasterAvailable, raster) << d.fallbackReason;
        const std::vector<pipeline::BenchRow> rows = pipeline::runBenchJob(job, raster, 2);
        ASSERT_EQ(rows.size(), 3u);
        for (const pipeline::BenchRow& row : rows) {
            const std::string test = std::string(raster ? "raster-" : "ray-") + row.text("mode");
            SCOPED_TRACE(test);
            EXPECT_EQ(row.text("raster"), raster ? "gl" : "ray-twin");
            const auto& exact = entry(d, test, "reference").report;
            ASSERT_TRUE(exact.metrics.rmse && exact.metrics.flip && exact.metrics.ssim);
            EXPECT_EQ(*row.number("rmse"), *exact.metrics.rmse);
            EXPECT_EQ(*row.number("flip"), *exact.metrics.flip);
            EXPECT_EQ(*row.number("ssim"), *exact.metrics.ssim);
            EXPECT_EQ(*row.number("coverage_mismatch"), double(exact.coverageMismatch));
            ASSERT_TRUE(exact.specular);
            EXPECT_EQ(*row.number("specular_loss"), exact.specular->loss);
            if (test == "ray-phong") {
                // The twin phong is the mesh reference: compared with itself.
                EXPECT_EQ(*row.number("mesh_rmse"), 0.0);
                continue;
            }
            const auto& mesh = entry(d, test, "ray-phong").report;
            EXPECT_EQ(*row.number("mesh_rmse"), *mesh.metrics.rmse);
            EXPECT_EQ(*row.number("mesh_flip"), *mesh.metrics.flip);
            EXPECT_EQ(*row.number("mesh_ssim"), *mesh.metrics.ssim);
        }
        // Not trivially equal: the modes differ from each other.
        EXPECT_GT(*rows[1].number("rmse"), 2 * *rows[2].number("rmse")); // gouraud loses the spot, phong keeps it
    }
}

// An OBJ's file name is an object's name in the report: inside the page's scripts no '<' of it may
// stay ("</script>" would end the script, "<!--<script" make the parser swallow the rest of the
// page), and the inspector escapes it where it shows it (pipeline/report/report.js, readout).
TEST(PipeDiff, MarkupInAnObjectNameCannotEndOrBendTheReportsScripts) {
    const fs::path dir = fs::temp_directory_path() / ("pipe_diff_markup_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const std::string objName = "a<!--<script><img src=x onerror=alert(1)>"; // a file name has no /
    std::ofstream(dir / (objName + ".obj")) << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
    std::ofstream(dir / "scene.json")
        << R"({"image": {"width": 24, "height": 16}, "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
              "lights": [{"type": "ambient", "color": [0.2, 0.2, 0.2]}, {"type": "point", "position": [0, 0, 3], "color": [1, 1, 1]}],
              "objects": [{"shape": "mesh", "file": ")"
        << objName << R"(.obj"}]})";
    core::Scene scene = core::loadScene(dir / "scene.json");
    pipeline::DiffOptions o;
    o.out = dir / "report";
    o.progress = false;
    pipeline::runDiff(scene, "scene.json", o);
    const std::string html = core::readInputFile(o.out / "report.html", "report");
    // Every script element's text, and every data script, holds no '<' at all.
    size_t scripts = 0;
    for (size_t at = html.find("<script>"); at != std::string::npos; at = html.find("<script>", at + 1)) {
        const size_t end = html.find("</script>", at);
        ASSERT_NE(end, std::string::npos);
        const std::string body = html.substr(at + 8, end - at - 8);
        if (body.find("SD.init(") != std::string::npos) {
            ++scripts;
            EXPECT_EQ(body.find('<'), std::string::npos) << body.substr(0, 400);
            EXPECT_NE(body.find("\\u003cscript"), std::string::npos) << "the name is not in the page's data";
        }
    }
    EXPECT_EQ(scripts, 1u);
    for (const auto& e : fs::directory_iterator(o.out)) {
        if (e.path().string().ends_with(".data.js")) {
            EXPECT_EQ(core::readInputFile(e.path(), "data script").find('<'), std::string::npos) << e.path();
        }
    }
    // Outside the scripts the name is HTML-escaped text.
    EXPECT_EQ(html.find("<img src=x"), std::string::npos);
    fs::remove_all(dir);
}
