// `shadediff view` as a scripted process under an Xvfb that xvfb-run starts for the test: the key
// script, numbered screenshots, the HUD (checked pixel by pixel against the same text drawn by the
// comparator's font on the CPU), the live reference (split, difference) against `ray`, the
// wireframe and vertex dots against the mesh projected here, shininess and light keys against
// `raster` of the changed scene, and bad scripts (exit 2, one line, naming the item).
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "cmp/compare.h"
#include "cmp/maps.h"
#include "core/image.h"
#include "core/scene.h"
#include "core/shading.h"
#include "gl/viewer.h"
#include "gl_test_support.h"
#include "test_support.h"

namespace {

using testutil::lineCount;
using testutil::q;

const std::string kExe = SHADEDIFF_EXE;
constexpr int kW = 240, kH = 160;
// The HUD box's layout (raster/src/hud.h): 3 pixels of padding, 9 pixels a line, 6 a character.
constexpr int kPad = 3, kLine = 9, kAdvance = 6;

// A lit sphere; `shininess` and the point light's x are parameters for the key tests.
std::filesystem::path writeScene(const gltest::TempDir& dir, const std::string& name = "scene.json",
                                 const std::string& shininess = "32", const std::string& lightX = "2") {
    auto file = dir / name;
    std::ofstream(file) << R"({
  "image": { "width": 240, "height": 160, "background": [0.1, 0.1, 0.2] },
  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.8, 0.3, 0.3], "specular": [1, 1, 1], "shininess": )"
                        << shininess << R"( } },
  "lights": [ { "type": "ambient", "color": [0.1, 0.1, 0.1] },
              { "type": "point", "position": [)"
                        << lightX << R"(, 2, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1, "material": "m" } ]
})";
    return file;
}

// `shadediff view SCENE ARGS` under its own Xvfb; returns the exit status, the output in `out`.
int view(const std::filesystem::path& scene, const std::string& args, std::string* out) {
    return gltest::runCommand(gltest::underXvfb(q(kExe) + " view " + q(scene) + " " + args), out);
}

// `shadediff raster SCENE ARGS` on EGL (no DISPLAY), to compare the viewer's screenshots with.
int raster(const std::filesystem::path& scene, const std::string& args, std::string* out) {
    return gltest::runCommand("env -u DISPLAY " + q(kExe) + " raster " + q(scene) + " " + args, out);
}

// The largest difference of two images' values (same size asserted by the caller).
float worstDifference(const core::Image& a, const core::Image& b, int x0 = 0, int x1 = 1 << 30) {
    float worst = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = std::max(x0, 0); x < std::min(x1, a.width); ++x)
            for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a.at(x, y, c) - b.at(x, y, c)));
    return worst;
}

// How many pixels of HUD line `line` in `shot` differ from `text` drawn in white on black by the
// comparator's font at the place the HUD puts it (the whole line's band, the box's width).
int hudLineMismatches(const core::Image& shot, int line, const std::string& text) {
    int y0 = kPad + line * kLine, width = int(text.size()) * kAdvance - 1;
    core::Image expected;
    expected.width = width + kPad;
    expected.height = y0 + 7;
    expected.channels = {"R", "G", "B"};
    expected.pixels.assign(size_t(expected.width) * size_t(expected.height) * 3, 0.0f);
    cmp::drawText(expected, kPad, y0, text, glm::vec3(1.0f));
    int bad = 0;
    for (int y = y0; y < y0 + 7; ++y)
        for (int x = kPad; x < kPad + width; ++x)
            for (int c = 0; c < 3; ++c) bad += std::abs(shot.at(x, y, c) - expected.at(x, y, c)) > 1e-6f;
    return bad;
}

// The live metrics' HUD lines: a specular loss that rounds to zero reads 0.000, never -0.000
// (a raster a hair brighter than the reference); a real negative loss keeps its sign.
TEST(GlView, MetricsLineNeverShowsANegativeZero) {
    EXPECT_EQ(gl::liveMetricsLine(0.01, 0.02, -0.0001, 0, 1), "rmse 0.0100  flip 0.0200\nspec loss 0.000  missed 0 of 1");
    EXPECT_EQ(gl::liveMetricsLine(0.01, 0.02, -0.0, 0, 0), "rmse 0.0100  flip 0.0200\nspec loss 0.000  missed 0 of 0");
    EXPECT_EQ(gl::liveMetricsLine(0.01, 0.02, -0.0126, 1, 2), "rmse 0.0100  flip 0.0200\nspec loss -0.013  missed 1 of 2");
}

TEST(GlView, KeyScriptSavesNumberedScreenshotsWithTheHud) {
    gltest::TempDir dir("gl_view_script");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys '2,wait 3,S,A,H,S' --shot-dir " + q(dir.path), &out), 0) << out;
    ASSERT_TRUE(std::filesystem::exists(dir / "shot-0001.png")) << out;
    ASSERT_TRUE(std::filesystem::exists(dir / "shot-0002.png")) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "shot-0003.png")) << out;
    core::Image first = core::readImage(dir / "shot-0001.png"), second = core::readImage(dir / "shot-0002.png");
    ASSERT_EQ(first.width, kW);
    ASSERT_EQ(first.height, kH);
    // The state after "2" and after "A" (the next AOV, ambient), as the HUD's first line says it.
    EXPECT_EQ(hudLineMismatches(first, 0, "mode gouraud  spec phong  aov color"), 0);
    EXPECT_EQ(hudLineMismatches(second, 0, "mode gouraud  spec phong  aov ambient"), 0);
    EXPECT_GT(hudLineMismatches(first, 0, "mode phong  spec phong  aov color"), 0); // the check can fail
    // The second line: the scene's triangle count, the number `info` prints for the same file.
    size_t tris = core::loadScene(scene).triangleCount();
    std::string trisLine = "tris " + std::to_string(tris) + ": sphere " + std::to_string(tris);
    EXPECT_EQ(hudLineMismatches(first, 1, trisLine), 0);
    ASSERT_EQ(gltest::runCommand(q(kExe) + " info " + q(scene), &out), 0) << out;
    EXPECT_NE(out.find("triangles: " + std::to_string(tris)), std::string::npos) << out;
    // The third: the shininess scale and the selected light (the scene's second, the point light).
    EXPECT_EQ(hudLineMismatches(first, 2, "shininess x1  light 2 (2.00 2.00 3.00)"), 0);
    // H (pressed before the second shot) adds the key list under the frame-time line.
    EXPECT_EQ(hudLineMismatches(second, 4, "drag: orbit  wheel: zoom"), 0);
    EXPECT_NE(hudLineMismatches(first, 4, "drag: orbit  wheel: zoom"), 0);
    // Below the HUD the image is the render: the ambient layer is darker than the colour at the
    // sphere's lit centre.
    EXPECT_GT(first.at(kW / 2, kH / 2, 0), second.at(kW / 2, kH / 2, 0) + 0.1f);
}

// --no-hud: the screenshot is the rasterizer's image, as `raster` writes it (8-bit sRGB; the
// viewer encodes in GLSL, raster in C++: at most one level apart); with the HUD the pixels outside
// its box are the same.
TEST(GlView, NoHudScreenshotIsTheRasterImage) {
    gltest::TempDir dir("gl_view_nohud");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(
        view(scene,
             "--keys 'wait 2,S' --no-hud --shot-dir " + q(dir.path) + " --screenshot " + q(dir / "hud-off-last.png"),
             &out),
        0)
        << out;
    ASSERT_EQ(view(scene, "--keys 'wait 2' --screenshot " + q(dir / "hud.png"), &out), 0) << out;
    ASSERT_EQ(raster(scene, "-o " + q(dir / "r.png"), &out), 0) << out;
    core::Image shot = core::readImage(dir / "shot-0001.png"), last = core::readImage(dir / "hud-off-last.png");
    core::Image hud = core::readImage(dir / "hud.png"), ras = core::readImage(dir / "r.png");
    ASSERT_EQ(shot.pixels.size(), ras.pixels.size());
    float worst = 0;
    for (size_t i = 0; i < shot.pixels.size(); ++i) worst = std::max(worst, std::abs(shot.pixels[i] - ras.pixels[i]));
    EXPECT_LE(worst, 1.0f / 255.0f + 1e-6f);
    EXPECT_EQ(shot.pixels, last.pixels); // S and --screenshot save the same frame
    // The HUD's four lines end at row 3 + 4 * 9 - 2 + 3 = 40; below it the images agree exactly.
    int boxBottom = kPad + 4 * kLine - 2 + kPad, differ = 0, inBox = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            for (int c = 0; c < 3; ++c) {
                bool same = hud.at(x, y, c) == shot.at(x, y, c);
                if (y >= boxBottom) differ += !same;
                else inBox += !same;
            }
    EXPECT_EQ(differ, 0);
    EXPECT_GT(inBox, 100); // the HUD is there
}

// Split view, its divider dragged from the middle to column 60, after `sync` (the reference
// complete): left of the divider the raster image, the divider white, right of it `ray`'s image of
// the same view (the window encodes sRGB on the GPU, `ray` on the CPU: one 8-bit level at most).
TEST(GlView, SplitShowsRasterLeftAndTheConvergedReferenceRight) {
    gltest::TempDir dir("gl_view_split");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys 'C,drag 120 80 60 80,sync,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    ASSERT_EQ(raster(scene, "-o " + q(dir / "r.png"), &out), 0) << out;
    ASSERT_EQ(gltest::runCommand(q(kExe) + " ray " + q(scene) + " -o " + q(dir / "ray.png"), &out), 0) << out;
    core::Image shot = core::readImage(dir / "shot-0001.png"), ras = core::readImage(dir / "r.png"),
                ray = core::readImage(dir / "ray.png");
    ASSERT_EQ(shot.width, kW);
    ASSERT_EQ(ray.width, kW);
    const int divider = 60;
    float worstLeft = 0, worstRight = 0;
    double sumRight = 0;
    int whiteDivider = 0, whiteMiddle = 0, rightCount = 0;
    for (int y = 0; y < kH; ++y) {
        whiteDivider += shot.at(divider, y, 0) == 1.0f && shot.at(divider, y, 1) == 1.0f && shot.at(divider, y, 2) == 1.0f;
        whiteMiddle += shot.at(kW / 2, y, 0) == 1.0f && shot.at(kW / 2, y, 1) == 1.0f && shot.at(kW / 2, y, 2) == 1.0f;
        for (int x = 0; x < kW; ++x)
            for (int c = 0; c < 3; ++c) {
                if (x < divider) worstLeft = std::max(worstLeft, std::abs(shot.at(x, y, c) - ras.at(x, y, c)));
                if (x > divider) {
                    float d = std::abs(shot.at(x, y, c) - ray.at(x, y, c));
                    worstRight = std::max(worstRight, d);
                    sumRight += d;
                    ++rightCount;
                }
            }
    }
    EXPECT_EQ(whiteDivider, kH);
    EXPECT_EQ(whiteMiddle, 0); // the divider left the middle
    EXPECT_LE(worstLeft, 1.0f / 255.0f + 1e-6f);
    EXPECT_LE(worstRight, 1.0f / 255.0f + 1e-6f);
    EXPECT_LE(sumRight / rightCount, 1e-3);
}

// The HUD's live metrics of raster Gouraud against the converged exact reference are what the
// comparator computes from `ray`'s and `raster`'s EXR files of the same view: rmse and flip of the
// colour, the specular layer's energy loss and highlights missed.
TEST(GlView, LiveMetricsAreTheComparatorsOnRayAndRaster) {
    gltest::TempDir dir("gl_view_metrics");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys '2,C,sync,S' --shot-dir " + q(dir.path), &out), 0) << out;
    ASSERT_EQ(raster(scene, "--shading gouraud -o " + q(dir / "r.exr"), &out), 0) << out;
    ASSERT_EQ(gltest::runCommand(q(kExe) + " ray " + q(scene) + " -o " + q(dir / "ray.exr"), &out), 0) << out;
    cmp::CompareOptions o;
    o.metrics = {cmp::Metric::Rmse, cmp::Metric::Flip};
    cmp::Report r = cmp::compareFiles(dir / "ray.exr", dir / "r.exr", o);
    ASSERT_TRUE(r.specular.has_value());
    EXPECT_GT(r.specular->loss, 0.05); // Gouraud loses part of the highlight: the line says something
    char first[64], second[64];
    std::snprintf(first, sizeof first, "rmse %.4f  flip %.4f", *r.metrics.rmse, *r.metrics.flip);
    std::snprintf(second, sizeof second, "spec loss %.3f  missed %d of %zu", r.specular->loss,
                  r.specular->highlightsMissed, r.specular->highlights.size());
    core::Image shot = core::readImage(dir / "shot-0001.png");
    // Lines 4 and 5 are the comparison's state and the reference's time; the metrics follow.
    EXPECT_EQ(hudLineMismatches(shot, 6, first), 0) << first;
    EXPECT_EQ(hudLineMismatches(shot, 7, second), 0) << second;
}

// The distance in RGB between two colours.
float distance(glm::vec3 a, glm::vec3 b) { return glm::length(a - b); }
glm::vec3 pixel(const core::Image& im, int x, int y) { return {im.at(x, y, 0), im.at(x, y, 1), im.at(x, y, 2)}; }

// The difference view: raster Phong against the ray caster's Phong twin (E) agree, so the heat map
// over the sphere is magma's bottom colour; raster Gouraud against the exact reference loses the
// highlight, which shows. The colour bar at the right edge runs from magma(0) up to magma(1).
TEST(GlView, DifferenceViewIsZeroWhereTheModesAgree) {
    gltest::TempDir dir("gl_view_diff");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys 'E,C,C,C,sync,S,E,2,sync,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    core::Image twin = core::readImage(dir / "shot-0001.png"), gouraud = core::readImage(dir / "shot-0002.png");
    ASSERT_EQ(twin.width, kW);
    // The sphere (radius 1 at distance 4, fovy 40) covers a disc of about 57 pixels; 45 is inside.
    float worstTwin = 0, worstGouraud = 0;
    glm::vec3 zero = cmp::magma(0.0f);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            if ((x - kW / 2) * (x - kW / 2) + (y - kH / 2) * (y - kH / 2) < 45 * 45) {
                worstTwin = std::max(worstTwin, distance(pixel(twin, x, y), zero));
                worstGouraud = std::max(worstGouraud, distance(pixel(gouraud, x, y), zero));
            }
    EXPECT_LE(worstTwin, distance(cmp::magma(0.05f), zero)); // a mean difference under 0.005
    EXPECT_GE(worstGouraud, distance(cmp::magma(0.3f), zero)) << "the lost highlight does not show";
    EXPECT_LE(distance(pixel(twin, kW - 4, kH - 1), zero), 3.0f / 255.0f);
    EXPECT_LE(distance(pixel(twin, kW - 4, 0), cmp::magma(1.0f)), 3.0f / 255.0f);
}

// The distance from point p to the segment a-b (pixels).
float segmentDistance(glm::vec2 p, glm::vec2 a, glm::vec2 b) {
    glm::vec2 ab = b - a;
    float t = glm::clamp(glm::dot(p - a, ab) / std::max(glm::dot(ab, ab), 1e-12f), 0.0f, 1.0f);
    return glm::length(p - (a + t * ab));
}

// W: the pixels the wireframe changes all lie on the triangles' edges (projected here from the
// loaded mesh with the scene's camera, independently of the GL path), and every edge, the quad's
// inner diagonal included, is drawn along its whole length.
TEST(GlView, WireframePixelsLieOnTriangleEdges) {
    gltest::TempDir dir("gl_view_wire");
    auto scene = dir / "quad.json";
    std::ofstream(scene) << R"({
  "image": { "width": 240, "height": 160, "background": [0.1, 0.1, 0.2] },
  "camera": { "eye": [0.3, 0.2, 3], "target": [0, 0, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.5, 0.5, 0.5], "specular": [0, 0, 0], "shininess": 8 } },
  "lights": [ { "type": "ambient", "color": [0.3, 0.3, 0.3] } ],
  "objects": [ { "shape": "quad", "material": "m" } ]
})";
    std::string out;
    ASSERT_EQ(view(scene, "--keys 'S,W,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    core::Image plain = core::readImage(dir / "shot-0001.png"), wire = core::readImage(dir / "shot-0002.png");
    ASSERT_EQ(wire.width, kW);
    core::Scene sc = core::loadScene(scene);
    glm::mat4 clipFromWorld = sc.camera.clipFromView(float(kW) / float(kH)) * sc.camera.viewFromWorld();
    std::vector<std::pair<glm::vec2, glm::vec2>> edges;
    const core::Mesh& mesh = sc.objects.at(0).mesh;
    auto project = [&](glm::vec3 p) {
        glm::vec4 c = clipFromWorld * glm::vec4(p, 1.0f);
        glm::vec2 ndc = glm::vec2(c) / c.w;
        return glm::vec2((ndc.x + 1) * 0.5f * kW, (1 - ndc.y) * 0.5f * kH); // pixel units, top-left origin
    };
    for (const glm::uvec3& t : mesh.triangles)
        for (int e = 0; e < 3; ++e) edges.push_back({project(mesh.positions[t[e]]), project(mesh.positions[t[(e + 1) % 3]])});
    ASSERT_EQ(edges.size(), 6u); // two triangles; the diagonal twice
    std::vector<glm::vec2> changed;
    int offEdge = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (pixel(plain, x, y) == pixel(wire, x, y)) continue;
            glm::vec2 centre(x + 0.5f, y + 0.5f);
            float nearest = 1e9f;
            for (auto& [a, b] : edges) nearest = std::min(nearest, segmentDistance(centre, a, b));
            offEdge += nearest > 1.5f;
            changed.push_back(centre);
        }
    EXPECT_EQ(offEdge, 0) << "of " << changed.size() << " changed pixels";
    int samples = 0, covered = 0;
    for (auto& [a, b] : edges) {
        int n = int(glm::length(b - a));
        for (int i = 1; i < n; ++i) {
            glm::vec2 p = a + (b - a) * (float(i) / float(n));
            bool hit = false;
            for (glm::vec2 c : changed) hit = hit || glm::length(c - p) <= 1.5f;
            ++samples;
            covered += hit;
        }
    }
    EXPECT_GT(samples, 400);
    EXPECT_GE(covered, samples * 95 / 100) << covered << " of " << samples << " edge points drawn";
}

// ] doubles the shininess: the raster side is `raster` of the scene written with shininess 64, and
// the reference follows the change (the split's right half is `ray` of that scene); [ [ quarters it.
TEST(GlView, BracketsScaleTheShininessOfRasterAndReference) {
    gltest::TempDir dir("gl_view_shine");
    auto scene = writeScene(dir), sharp = writeScene(dir, "sharp.json", "64"), broad = writeScene(dir, "broad.json", "8");
    std::string out;
    ASSERT_EQ(view(scene, "--keys '],C,sync,S,C,C,C,[,[,[,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    for (auto [file, args] : {std::pair{"r64.png", sharp}, std::pair{"r8.png", broad}})
        ASSERT_EQ(raster(args, "-o " + q(dir / file), &out), 0) << out;
    ASSERT_EQ(gltest::runCommand(q(kExe) + " ray " + q(sharp) + " -o " + q(dir / "ray64.png"), &out), 0) << out;
    core::Image split = core::readImage(dir / "shot-0001.png"), quarter = core::readImage(dir / "shot-0002.png");
    core::Image r64 = core::readImage(dir / "r64.png"), r8 = core::readImage(dir / "r8.png");
    core::Image ray64 = core::readImage(dir / "ray64.png");
    const float level = 1.0f / 255.0f + 1e-6f;
    EXPECT_LE(worstDifference(split, r64, 0, kW / 2), level);
    EXPECT_LE(worstDifference(split, ray64, kW / 2 + 1), level);
    EXPECT_LE(worstDifference(quarter, r8), level);
    EXPECT_GT(worstDifference(r64, r8), 0.05f); // the scale shows: the check can fail
}

// + doubles and - halves the sphere's segments and rings: the HUD's tris line says the count `info`
// prints for the scene written with those numbers (sphere 2 * segments * (rings - 1)), and below
// the HUD the image is `raster` of that scene.
TEST(GlView, PlusAndMinusRetessellateTheShapes) {
    gltest::TempDir dir("gl_view_tess");
    auto sphere = [&](const std::string& name, int segments, int rings) {
        auto file = dir / name;
        std::ofstream(file) << R"({ "image": { "width": 240, "height": 160 }, "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "fovy": 40 },
  "lights": [ { "type": "point", "position": [2, 2, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1, "segments": )"
                            << segments << R"(, "rings": )" << rings << R"(, "transform": { "translate": [0.2, 0, 0] } } ] })";
        return file;
    };
    auto scene = sphere("scene.json", 8, 4), fine = sphere("fine.json", 16, 8), coarse = sphere("coarse.json", 4, 2);
    std::string out;
    ASSERT_EQ(view(scene, "--keys '+,S,-,-,S' --shot-dir " + q(dir.path), &out), 0) << out;
    core::Image doubled = core::readImage(dir / "shot-0001.png"), halved = core::readImage(dir / "shot-0002.png");
    for (auto [shot, file, tess, tris] : {std::tuple{&doubled, fine, "x2", 224}, std::tuple{&halved, coarse, "x1/2", 8}}) {
        ASSERT_EQ(gltest::runCommand(q(kExe) + " info " + q(file), &out), 0) << out;
        EXPECT_NE(out.find("triangles: " + std::to_string(tris)), std::string::npos) << out;
        std::string n = std::to_string(tris);
        EXPECT_EQ(hudLineMismatches(*shot, 1, "tris " + n + " (tess " + tess + "): sphere " + n), 0) << tess;
    }
    ASSERT_EQ(raster(fine, "-o " + q(dir / "fine.png"), &out), 0) << out;
    core::Image expected = core::readImage(dir / "fine.png");
    ASSERT_EQ(expected.width, kW);
    float worst = 0, changed = 0; // rows below the HUD's box (4 lines)
    for (int y = kPad + 5 * kLine; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            for (int c = 0; c < 3; ++c) {
                worst = std::max(worst, std::abs(doubled.at(x, y, c) - expected.at(x, y, c)));
                changed = std::max(changed, std::abs(halved.at(x, y, c) - expected.at(x, y, c)));
            }
    EXPECT_LE(worst, 1.0f / 255.0f + 1e-6f);
    EXPECT_GT(changed, 0.05f); // 8 triangles look different: the check can fail
}

// Right-drag moves the selected light (the point light, the first movable one) parallel to the
// image plane: 30 pixels right at its view depth 1 (eye z 4, light z 3) are
// 30 * 2 * 1 * tan(20 deg) / 160 = 0.13649 world units along +x.
TEST(GlView, RightDragMovesTheLight) {
    gltest::TempDir dir("gl_view_light");
    auto scene = writeScene(dir);
    auto moved = writeScene(dir, "moved.json", "32", "2.136486");
    std::string out;
    ASSERT_EQ(view(scene, "--keys 'Tab,rdrag 100 50 130 50,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    ASSERT_EQ(raster(moved, "-o " + q(dir / "m.png"), &out), 0) << out;
    ASSERT_EQ(raster(scene, "-o " + q(dir / "o.png"), &out), 0) << out;
    core::Image shot = core::readImage(dir / "shot-0001.png"), expected = core::readImage(dir / "m.png"),
                original = core::readImage(dir / "o.png");
    EXPECT_LE(worstDifference(shot, expected), 1.0f / 255.0f + 1e-6f);
    EXPECT_GT(worstDifference(shot, original), 0.01f);
}

// V: dots at the vertices coloured by the specular term Gouraud computes there. Every pixel the dots
// change lies within 2.5 pixels of a projected vertex; the brightest dot has the sRGB value of the
// largest vertex specular (core::shade at the front vertices, computed here) and sits on a vertex
// whose specular is near that largest one.
TEST(GlView, VertexDotsShowTheGouraudSpecular) {
    gltest::TempDir dir("gl_view_dots");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys '2,S,V,S' --no-hud --shot-dir " + q(dir.path), &out), 0) << out;
    core::Image plain = core::readImage(dir / "shot-0001.png"), dots = core::readImage(dir / "shot-0002.png");
    core::Scene sc = core::loadScene(scene);
    glm::mat4 clipFromWorld = sc.camera.clipFromView(float(kW) / float(kH)) * sc.camera.viewFromWorld();
    const core::Mesh& mesh = sc.objects.at(0).mesh;
    const core::Material& mat = sc.materials.at(0);
    std::vector<glm::vec2> projected;
    std::vector<float> spec;
    float maxSpec = 0;
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        glm::vec4 c = clipFromWorld * glm::vec4(mesh.positions[v], 1.0f);
        glm::vec2 ndc = glm::vec2(c) / c.w;
        projected.push_back({(ndc.x + 1) * 0.5f * kW, (1 - ndc.y) * 0.5f * kH});
        core::SurfacePoint p;
        p.position = mesh.positions[v];
        p.toEye = glm::normalize(sc.camera.eye - p.position);
        p.normal = mesh.normals[v];
        p.ks = mat.specular;
        p.shininess = mat.shininess;
        float s = glm::dot(p.normal, p.toEye) > 0 ? core::shade(sc.lights, sc.specularModel, p).specular.r : 0.0f;
        spec.push_back(s);
        maxSpec = std::max(maxSpec, s);
    }
    ASSERT_GT(maxSpec, 0.5f); // the highlight is on the front
    int changed = 0, offVertex = 0;
    float brightest = -1;
    glm::vec2 at(0);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            if (pixel(plain, x, y) == pixel(dots, x, y)) continue;
            ++changed;
            glm::vec2 c(x + 0.5f, y + 0.5f);
            float nearest = 1e9f;
            for (glm::vec2 p : projected) nearest = std::min(nearest, glm::length(c - p));
            offVertex += nearest > 2.5f;
            if (dots.at(x, y, 0) > brightest) {
                brightest = dots.at(x, y, 0);
                at = c;
            }
        }
    EXPECT_GT(changed, 200);
    EXPECT_EQ(offVertex, 0) << "of " << changed;
    float encoded = maxSpec >= 1 ? 1.0f : 1.055f * std::pow(maxSpec, 1.0f / 2.4f) - 0.055f;
    EXPECT_NEAR(brightest, encoded, 2.0f / 255.0f);
    bool onBright = false;
    for (size_t v = 0; v < projected.size(); ++v) onBright = onBright || (glm::length(at - projected[v]) <= 2.5f && spec[v] >= 0.9f * maxSpec);
    EXPECT_TRUE(onBright) << "brightest dot at " << at.x << ", " << at.y;
}

// A bad script is refused before the display is needed (exit 2 without DISPLAY, one line naming
// the item); a good one without a display is still exit 3.
TEST(GlView, BadKeyScriptsAreOneLineExit2) {
    gltest::TempDir dir("gl_view_bad");
    auto scene = writeScene(dir);
    struct Case {
        std::string keys, says;
    };
    const Case cases[] = {
        {"Z", "--keys item 1 'Z': not a key"},
        {"2,,S", "--keys item 2 is empty"},
        {"", "--keys item 1 is empty"},
        {"2,wait 0", "--keys item 2 'wait 0'"},
        {"wait 100001", "'wait 100001'"},
        {"wait 3.5", "'wait 3.5'"},
        {"drag 1 2 3", "'drag 1 2 3': a drag is"},
        {"sync 2", "'sync 2': not a key"},
    };
    for (const Case& c : cases) {
        std::string out;
        EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --keys '" + c.keys + "'", &out),
                  2)
            << c.keys << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << c.keys << ": " << out;
        EXPECT_NE(out.find(c.says), std::string::npos) << c.keys << ": " << out;
    }
    std::string out;
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --keys '2,wait 10,S,a,s'", &out),
              3)
        << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "shot-0001.png"));
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --keys S --shot-dir " +
                                     q(dir / "missing"),
                                 &out),
              3)
        << out;
    EXPECT_NE(out.find("missing"), std::string::npos) << out;
}

// A quad-only scene: `=` (the unshifted +, also in a script) finds nothing to tessellate, and the
// HUD keeps the count without a factor and says so; shininess below 1 is a fraction like the
// tessellation's. An empty scene's tris line ends at its count, and --stats without a reference
// says "none" instead of a number.
TEST(GlView, HudStatesWhatTheKeysDidNotChange) {
    gltest::TempDir dir("gl_view_hudtext");
    auto quad = dir / "quad.json", empty = dir / "empty.json";
    std::ofstream(quad) << R"({ "image": { "width": 240, "height": 160 }, "camera": { "eye": [0, 0, 3], "target": [0, 0, 0], "fovy": 40 },
  "lights": [ { "type": "ambient", "color": [1, 1, 1] } ],
  "objects": [ { "shape": "quad", "positions": [[-1, 1, 0], [1, 1, 0], [-1, -1, 0], [1, -1, 0]], "uvs": [[0, 1], [1, 1], [0, 0], [1, 0]] } ] })";
    std::ofstream(empty) << R"({ "image": { "width": 240, "height": 160 } })";
    std::string out;
    ASSERT_EQ(view(quad, "--keys '=,[,[,[,[,[,[,[,S' --shot-dir " + q(dir.path), &out), 0) << out;
    core::Image shot = core::readImage(dir / "shot-0001.png");
    EXPECT_EQ(hudLineMismatches(shot, 1, "tris 2: quad 2"), 0) << out;
    EXPECT_EQ(hudLineMismatches(shot, 2, "shininess x1/64"), 0) << out; // seven [ stop at 1/64
    EXPECT_EQ(hudLineMismatches(shot, 4, "+/-: nothing to tessellate"), 0) << out;
    ASSERT_EQ(view(empty, "--keys 'wait 4' --stats --screenshot " + q(dir / "empty.png"), &out), 0) << out;
    EXPECT_EQ(hudLineMismatches(core::readImage(dir / "empty.png"), 1, "tris 0   "), 0) << out; // no colon after it
    EXPECT_NE(out.find("none while the reference renders (0 frames)"), std::string::npos) << out;
    EXPECT_EQ(out.find("nan"), std::string::npos) << out;
}

// Flicker: the HUD says which image is on screen, and it is that image: the "raster" frame is
// `raster`'s image below the HUD, the "ref" frame 30 frames later is not. The second shot is
// exactly 30 frames after the first (the first S's frame, then `wait 29` draws 29, then S), so
// the two always fall in opposite halves of the flicker's 60-frame period; with `wait 30` they
// were 31 apart and fell in the same half when the first was the last frame of a half.
TEST(GlView, FlickerSaysWhichImageIsShown) {
    gltest::TempDir dir("gl_view_flicker");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(view(scene, "--keys '2,C,C,sync,S,wait 29,S' --shot-dir " + q(dir.path), &out), 0) << out;
    ASSERT_EQ(raster(scene, "--shading gouraud -o " + q(dir / "r.png"), &out), 0) << out;
    core::Image raster = core::readImage(dir / "r.png");
    int refShots = 0;
    for (const char* name : {"shot-0001.png", "shot-0002.png"}) {
        core::Image shot = core::readImage(dir / name);
        bool says = hudLineMismatches(shot, 5, "flicker: ref   ") == 0;
        bool saysRaster = hudLineMismatches(shot, 5, "flicker: raster") == 0;
        EXPECT_NE(says, saysRaster) << name;
        refShots += says;
        float worst = 0; // below the HUD's box (4 lines, the comparison's 3, the metrics' 2)
        for (int y = kPad + 10 * kLine; y < kH; ++y)
            for (int x = 0; x < kW; ++x)
                for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(shot.at(x, y, c) - raster.at(x, y, c)));
        if (saysRaster) EXPECT_LE(worst, 1.0f / 255.0f + 1e-6f) << name;
        else EXPECT_GT(worst, 0.02f) << name; // the reference keeps the highlight Gouraud loses
    }
    EXPECT_EQ(refShots, 1);
}

// A key-S shot that cannot be written (here a folder in the way) is one line on stderr and a line
// in the HUD; the session goes on (the next shot and --screenshot are saved) and the run's exit
// code is the failed shot's (2: bad output path), with one error line at the end.
TEST(GlView, FailedScreenshotKeepsTheSessionGoing) {
    gltest::TempDir dir("gl_view_shotfail");
    auto scene = writeScene(dir);
    std::filesystem::create_directory(dir / "shot-0001.png");
    std::filesystem::create_directory(dir / "shot-0003.png");
    std::string out;
    EXPECT_EQ(
        view(scene, "--keys 'S,S,S,wait 2' --shot-dir " + q(dir.path) + " --screenshot " + q(dir / "last.png"), &out),
        2)
        << out;
    EXPECT_TRUE(std::filesystem::is_regular_file(dir / "shot-0002.png")) << out;
    EXPECT_TRUE(std::filesystem::is_directory(dir / "shot-0003.png")) << out;
    auto count = [&](const std::string& what) {
        size_t n = 0;
        for (size_t at = out.find(what); at != std::string::npos; at = out.find(what, at + 1)) ++n;
        return n;
    };
    EXPECT_EQ(count("shadediff: view: screenshot not saved: "), 2u) << out;
    EXPECT_EQ(count("shot-0001.png: output is an existing folder"), 2u) << out; // its line and the last
    EXPECT_EQ(count("shadediff: error: 2 of 3 screenshots not saved (the first: "), 1u) << out;
    EXPECT_EQ(lineCount(out), 5u) << out; // two failures, two saved, the error
    EXPECT_EQ(hudLineMismatches(core::readImage(dir / "last.png"), 4, "s: shot-0003.png not saved"), 0) << out;
    EXPECT_NE(hudLineMismatches(core::readImage(dir / "shot-0002.png"), 4, "s: shot-0001.png not saved"), 0);
}

// --screenshot onto what it must not replace is refused before any window (no display needed):
// a FIFO (left as it is), a folder, a name with no image extension.
TEST(GlView, ScreenshotPathThatIsNotAFileIsRefused) {
    gltest::TempDir dir("gl_view_shotpath");
    auto scene = writeScene(dir);
    auto fifo = dir / "f.png";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
    std::filesystem::create_directory(dir / "d.png");
    const std::pair<std::filesystem::path, std::string> cases[] = {
        {fifo, "f.png: is an existing FIFO"},
        {"/dev/null", "/dev/null: is an existing character device"},
        {dir / "d.png", "d.png: is an existing folder"},
        {dir / "out.txt", "unknown image extension '.txt'"},
    };
    for (const auto& [path, says] : cases) {
        std::string out;
        EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --screenshot " + q(path), &out),
                  2)
            << path << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << out;
        EXPECT_NE(out.find(says), std::string::npos) << out;
    }
    EXPECT_TRUE(std::filesystem::is_fifo(fifo));
}

// The X server going away mid-run (a private Xvfb, killed once the first shot is saved) is one
// line and exit 3, not Xlib's lines and exit 1; no temporary is left.
TEST(GlView, LostDisplayIsOneLineExit3) {
    gltest::TempDir dir("gl_view_lostdisplay");
    auto scene = writeScene(dir);
    // Xvfb started in a subshell: not a job of this shell, which would report its kill on stderr.
    std::ofstream(dir / "run.sh") << "(Xvfb -displayfd 3 -screen 0 320x240x24 -nolisten tcp 3>'" << (dir / "display").string()
                                  << "' >/dev/null 2>&1 & echo $! > '" << (dir / "xvfb.pid").string() << "')\n"
                                     "for i in $(seq 100); do [ -s '" << (dir / "display").string() << "' ] && break; sleep 0.1; done\n"
                                     "d=:$(cat '" << (dir / "display").string() << "')\n"
                                     "DISPLAY=$d timeout 120 " << q(kExe) << " view " << q(scene)
                                  << " --shot-dir " << q(dir.path) << " --keys 'S,wait 100000' & v=$!\n"
                                     "for i in $(seq 600); do [ -e '" << (dir / "shot-0001.png").string() << "' ] && break; sleep 0.1; done\n"
                                     "kill -9 $(cat '" << (dir / "xvfb.pid").string() << "')\nwait $v\n";
    std::string out;
    EXPECT_EQ(gltest::runCommand("bash " + q(dir / "run.sh"), &out), 3) << out;
    ASSERT_TRUE(std::filesystem::exists(dir / "shot-0001.png")) << out;
    EXPECT_NE(out.find("shadediff: error: view on display :"), std::string::npos) << out;
    EXPECT_NE(out.find(": the display went away\n"), std::string::npos) << out;
    EXPECT_EQ(lineCount(out), 2u) << out; // the saved shot, the error
    for (const auto& e : std::filesystem::directory_iterator(dir.path))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

} // namespace
