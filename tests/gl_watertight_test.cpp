// The reference is watertight: where the rasterizer (llvmpipe) sees object k, the ray caster never
// sees another object or a farther surface away from a silhouette (cmp::splitCoverage's interior
// pixels), in all four of its modes and with --spp 4. The scenes put shared edges and vertices
// exactly on pixel centres (and, for --spp 4, on the sub-pixel sample positions), where a
// non-watertight traversal leaks: the quad of issue 11, grids of quads, cubes and every generated
// shape seen along an axis and rotated, and the assimp-testmodels OBJ corpus.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include "cmp/analysis.h"
#include "core/obj.h"
#include "gl/render.h"
#include "gl_test_support.h"
#include "rt/render.h"

namespace {

namespace fs = std::filesystem;

std::string num(double v) {
    std::ostringstream o;
    o.precision(17);
    o << v;
    return o.str();
}

// A scene file around `objects` (JSON), camera on +Z at distance `dist` looking at the origin.
core::Scene sceneWith(const std::string& objects, int w, int h, double dist, double fovy, const std::string& eye = "") {
    std::string e = eye.empty() ? "[0, 0, " + num(dist) + "]" : eye;
    std::string text = R"({ "image": { "width": )" + std::to_string(w) + R"(, "height": )" + std::to_string(h) +
                       R"( }, "camera": { "eye": )" + e + R"(, "target": [0, 0, 0], "fovy": )" + num(fovy) +
                       R"(, "near": 0.1, "far": 100 },
      "materials": { "m": { "diffuse": [0.6, 0.5, 0.4], "ambient": [0.3, 0.3, 0.3], "specular": [0.5, 0.5, 0.5], "shininess": 20 } },
      "lights": [ { "type": "ambient", "color": [0.3, 0.3, 0.3] },
                  { "type": "point", "position": [2, 3, 6], "color": [1, 1, 1] } ],
      "objects": [ )" + objects + " ] }";
    return core::loadSceneFromText(text, "watertight.json", ".");
}

// World units per pixel on the plane z = 0 seen from distance `dist` (the camera of sceneWith).
double pixelSize(double dist, double fovy, int h) { return 2 * dist * std::tan(fovy * M_PI / 360) / h; }

// Where a sub-pixel sample of an even --spp grid (offset 0.25 of a pixel) or a centre lies: the
// pixel corner at the image centre is the origin, so x = (k + offset) * pixelSize.
std::string translateTo(double offsetX, double offsetY) {
    return R"("translate": [)" + num(offsetX) + ", " + num(offsetY) + ", 0]";
}

struct Tally {
    size_t interior = 0, interiorDepth = 0, silhouette = 0;
};

// Renders raster phong once, the ray caster in each mode at --spp 1 and 4, and checks the split.
// checkAlpha: every pixel whose 3x3 raster neighbourhood is all one object must be fully covered
// in the --spp 4 image (no sub-pixel sample saw the background through a seam). Returns the
// pixels the rasterizer covers (a view that shows nothing proves nothing: callers check it).
size_t expectWatertight(const core::Scene& s, const std::string& what, bool checkAlpha) {
    SCOPED_TRACE(what);
    gl::RenderOptions go;
    go.shading = core::ShadingMode::Phong;
    go.backend = gl::Backend::Egl;
    core::Frame raster = gl::render(s, go);
    size_t covered = size_t(std::count_if(raster.object.begin(), raster.object.end(), [](uint32_t id) { return id; }));
    core::Image rasterImage = core::frameAllLayers(raster);
    for (core::ShadingMode mode : {core::ShadingMode::Exact, core::ShadingMode::Phong, core::ShadingMode::Gouraud,
                                   core::ShadingMode::Flat}) {
        for (int spp : {1, 4}) {
            rt::RenderOptions ro;
            ro.shading = mode;
            ro.spp = spp;
            ro.progress = false;
            core::Frame ray = rt::render(s, ro);
            cmp::CoverageSplit c = cmp::splitCoverage(core::frameAllLayers(ray), rasterImage);
            EXPECT_TRUE(c.fromObjectIds && c.fromDepth);
            std::string at;
            for (const cmp::CoveragePixel& p : c.examples)
                at += " (" + std::to_string(p.x) + ", " + std::to_string(p.y) + ": ray " + std::to_string(p.refObject) +
                      " at " + std::to_string(p.refDepth) + ", raster " + std::to_string(p.testObject) + " at " +
                      std::to_string(p.testDepth) + ")";
            EXPECT_EQ(c.interior, 0u) << core::toString(mode) << " spp " << spp << ":" << at;
            if (!checkAlpha || spp != 4) continue;
            const int w = s.width;
            size_t partial = 0;
            for (int y = 1; y + 1 < s.height; ++y)
                for (int x = 1; x + 1 < w; ++x) {
                    size_t i = size_t(y) * size_t(w) + size_t(x);
                    bool solid = raster.object[i] != 0;
                    for (int dy = -1; dy <= 1 && solid; ++dy)
                        for (int dx = -1; dx <= 1 && solid; ++dx)
                            solid = raster.object[size_t(y + dy) * size_t(w) + size_t(x + dx)] == raster.object[i];
                    partial += solid && ray.color[i].a < 1.0f;
                }
            EXPECT_EQ(partial, 0u) << core::toString(mode) << " spp 4: interior pixels with a sample on the background";
        }
    }
    return covered;
}

// The quad of issue 11: 800 x 400, its diagonal through pixel centres (61 holes without robust
// traversal, ambient light only).
TEST(Watertight, IssueQuad) {
    core::Scene s = sceneWith(R"({ "shape": "quad", "material": "m",
        "positions": [[0.1, 1.9, 0], [1.9, 1.9, 0], [0.1, 0.1, 0], [1.9, 0.1, 0]] })",
                              800, 400, 8, 30);
    s.lights.resize(1);
    EXPECT_GT(expectWatertight(s, "issue quad", true), 20000u); // 168 x 168 pixels
}

// Grids of quads (a subdivided plane facing the camera) whose vertices sit on pixel centres and,
// in a second grid, on the --spp 4 sample positions; cells of 3 x 3 pixels, diagonals through
// pixel centres too.
TEST(Watertight, GridsOfQuadsOnPixelCentres) {
    const int w = 160, h = 120;
    const double dist = 6, fovy = 30, px = pixelSize(dist, fovy, h);
    for (double offset : {0.5, 0.25}) {
        std::string grid = R"({ "shape": "plane", "material": "m", "size": [)" + num(36 * px) + ", " + num(36 * px) +
                           R"(], "subdivisions": [12, 12], "transform": { "rotate": [[90, 1, 0, 0]], )" +
                           translateTo(offset * px, offset * px) + " } }";
        EXPECT_GT(expectWatertight(sceneWith(grid, w, h, dist, fovy), "grid, offset " + num(offset), true), 1000u);
    }
}

// Cubes: axis-on with their edges on pixel centres, and rotated so that three faces meet at a
// visible corner (a leak there shows the inside: a farther surface of the same object).
TEST(Watertight, Cubes) {
    const int w = 160, h = 120;
    const double dist = 6, fovy = 30, px = pixelSize(dist, fovy, h);
    std::string axisOn = R"({ "shape": "cube", "material": "m", "size": )" + num(40 * px) +
                         R"(, "subdivisions": 4, "transform": { )" + translateTo(0.5 * px, 0.5 * px) + " } }";
    EXPECT_GT(expectWatertight(sceneWith(axisOn, w, h, dist, fovy), "cube axis-on", true), 1000u);
    std::string rotated = R"({ "shape": "cube", "material": "m", "size": 1.2, "subdivisions": 3,
        "transform": { "rotate": [[45, 0, 1, 0], [35.264389682754654, 1, 0, 0]] } })";
    EXPECT_GT(expectWatertight(sceneWith(rotated, w, h, dist, fovy), "cube on its corner", true), 1000u);
}

// Every generated shape, seen along an axis with its centre on a pixel centre (meridians and
// seams through pixel centres) and rotated.
TEST(Watertight, EveryGeneratedShape) {
    const int w = 128, h = 96;
    const double dist = 6, fovy = 30, px = pixelSize(dist, fovy, h);
    const std::string shapes[] = {
        R"("shape": "sphere", "radius": 0.7, "segments": 64, "rings": 32)",
        R"("shape": "plane", "size": [1.5, 1.2], "subdivisions": [8, 6])",
        R"("shape": "cube", "size": 1.0, "subdivisions": 2)",
        R"("shape": "torus", "major_radius": 0.7, "minor_radius": 0.25, "segments": 64, "rings": 32)",
        R"("shape": "cylinder", "radius": 0.5, "height": 1.2, "segments": 64, "rings": 4)",
        R"("shape": "cylinder", "radius": 0.5, "height": 1.2, "segments": 64, "rings": 2, "caps": false)",
        R"("shape": "quad")",
    };
    const std::string views[] = {
        // along +Y (the axis of sphere, torus and cylinder): the poles and centres on a pixel centre
        R"("rotate": [[90, 1, 0, 0]], )" + translateTo(0.5 * px, 0.5 * px),
        // along Z
        translateTo(0.5 * px, 0.5 * px),
        // rotated
        R"("rotate": [[30, 0, 1, 0], [-25, 1, 0, 0], [10, 0, 0, 1]])",
    };
    for (const std::string& shape : shapes) {
        int shown = 0; // views where it covers a fair part of the image (a plane edge-on covers none)
        for (const std::string& view : views) {
            std::string obj = "{ " + shape + R"(, "material": "m", "transform": { )" + view + " } }";
            shown += expectWatertight(sceneWith(obj, w, h, dist, fovy), shape + " | " + view, true) > 500 ? 1 : 0;
        }
        // Two of the three views at least: a flat shape is edge-on in one axis view, an open tube
        // seen along its axis shows little more than a ring.
        EXPECT_GE(shown, 2) << shape;
    }
}

// The assimp-testmodels OBJ files that load, each fitted to the view, seen from the front and
// from above at an angle.
TEST(Watertight, AssimpObjCorpus) {
    const fs::path dir = "/usr/share/assimp/models/OBJ";
    ASSERT_TRUE(fs::is_directory(dir)) << "install Debian's assimp-testmodels (scripts/setup.sh does)";
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".obj") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    size_t used = 0;
    for (const fs::path& file : files) {
        core::Scene probe;
        probe.materials.emplace_back();
        core::ObjLoadOptions opt;
        opt.useMtl = false; // as the scene's "material" key: the MTL files are not needed
        core::Mesh mesh;
        try {
            mesh = core::mergeObj(probe, core::loadObj(file, opt), 0);
        } catch (const core::Error&) {
            continue; // refused (tests/core_obj_test.cpp checks how)
        }
        if (mesh.triangleCount() == 0) continue;
        core::Bounds b = core::meshBounds(mesh);
        glm::vec3 c = 0.5f * (b.lo + b.hi);
        float extent = std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z});
        if (!(extent > 0)) continue;
        double scale = 1.6 / extent;
        size_t shown = 0;
        for (const std::string eye : {"[0, 0, 5]", "[2.5, 3, 3.5]"}) {
            std::string obj = R"({ "shape": "mesh", "file": ")" + file.string() + R"(", "material": "m",
                "transform": { "scale": )" + num(scale) + R"(, "translate": [)" + num(-c.x * scale) + ", " +
                              num(-c.y * scale) + ", " + num(-c.z * scale) + "] } }";
            shown = std::max(shown, expectWatertight(sceneWith(obj, 128, 96, 5, 40, eye),
                                                     file.filename().string() + " from " + eye, false));
        }
        EXPECT_GT(shown, 100u) << file.filename().string() << " shows (almost) nothing from either side";
        std::printf("  %s\n", file.filename().string().c_str());
        ++used;
    }
    std::printf("assimp OBJ models checked: %zu\n", used);
    EXPECT_GE(used, 8u); // the boxes, the cubes, regr01, the spider, WusonOBJ (those that load)
}

} // namespace
