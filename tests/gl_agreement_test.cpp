// The rasterizer (llvmpipe through EGL) against the ray caster on the same scenes and modes: the
// two implement one shading model, so over interior pixels they agree to float32 rounding.
// Bounds (from the issue): PSNR >= 90 dB and max abs <= 1e-3. Measured here: ~3e-5 at shininess
// 80. Rounding grows with shininess f (d/dbase of base^f is f base^(f-1)), so a scene with
// shininess 256 (shininess.json) still sits far below 1e-3; a 1/16-pixel camera shift costs 3.6e-3.
#include <algorithm>

#include "gl/render.h"
#include "gl_test_support.h"
#include "rt/render.h"

namespace {

using gltest::compareRgb;
using gltest::describe;
using gltest::interiorMask;

struct Pair {
    core::Frame ray;
    core::Frame raster;
};

Pair renderBoth(const core::Scene& scene, core::ShadingMode mode) {
    rt::RenderOptions ro;
    ro.shading = mode;
    ro.progress = false;
    gl::RenderOptions go;
    go.shading = mode;
    go.backend = gl::Backend::Egl;
    return {rt::render(scene, ro), gltest::render(scene, go)};
}

void expectAgreement(const core::Scene& scene, core::ShadingMode mode, const char* what) {
    Pair p = renderBoth(scene, mode);
    ASSERT_EQ(p.ray.width, p.raster.width);
    std::vector<char> mask = interiorMask(p.ray, p.raster);
    size_t covered = size_t(std::count_if(p.ray.object.begin(), p.ray.object.end(), [](uint32_t id) { return id != 0; }));
    size_t interior = size_t(std::count(mask.begin(), mask.end(), 1));
    // The interior must be most of what is covered, or the test would prove little.
    EXPECT_GT(interior, covered * 8 / 10);
    if (mode == core::ShadingMode::Flat) {
        // Flat shading is discontinuous at every triangle edge, as coverage is at a silhouette: a
        // pixel centre within rounding of an edge may go to either triangle (a tie, like a nearest
        // texel boundary; symmetric scenes put many edges through pixel centres). Such pixels must
        // sit next to a facet edge, be at most 0.1 % of covered, and are left out of the statistics.
        const int w = p.ray.width;
        size_t facetMismatch = 0;
        std::vector<char> facetInterior = mask;
        for (size_t i = 0; i < mask.size(); ++i) {
            if (!mask[i]) continue;
            bool edge = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    edge = edge || p.ray.normal[size_t(int(i) + dy * w + dx)] != p.ray.normal[i];
            bool same = glm::length(p.ray.normal[i] - p.raster.normal[i]) <= 1e-3f;
            if (!same) {
                ++facetMismatch;
                EXPECT_TRUE(edge) << "another facet away from a facet edge at (" << i % size_t(w) << ", " << i / size_t(w) << ")";
            }
            facetInterior[i] = same;
        }
        EXPECT_LE(double(facetMismatch), 1e-3 * double(covered)) << facetMismatch << " pixels see another facet";
        mask = facetInterior;
    }
    auto s = compareRgb(p.ray.color, p.raster.color, mask);
    SCOPED_TRACE(std::string(what) + " " + core::toString(mode) + ": " + describe(s, p.ray.width));
    EXPECT_EQ(s.nonFinite, 0u);
    EXPECT_GE(s.psnr(), 90.0);
    EXPECT_LE(s.maxAbs, 1e-3);
    // The components agree as well as the total (each is a partial sum of the same model).
    EXPECT_LE(compareRgb(p.ray.specular, p.raster.specular, mask).maxAbs, 1e-3);
    EXPECT_LE(compareRgb(p.ray.diffuse, p.raster.diffuse, mask).maxAbs, 1e-3);
    EXPECT_LE(compareRgb(p.ray.ambient, p.raster.ambient, mask).maxAbs, 1e-3);
    EXPECT_LE(compareRgb(p.ray.normal, p.raster.normal, mask).maxAbs, 1e-3);
}

TEST(GlAgreement, PhongMatchesRayOnAllLights) { expectAgreement(gltest::allLights(), core::ShadingMode::Phong, "all-lights"); }
TEST(GlAgreement, GouraudMatchesRayOnAllLights) { expectAgreement(gltest::allLights(), core::ShadingMode::Gouraud, "all-lights"); }
TEST(GlAgreement, FlatMatchesRayOnAllLights) { expectAgreement(gltest::allLights(), core::ShadingMode::Flat, "all-lights"); }
TEST(GlAgreement, PhongMatchesRayOnShininess) { expectAgreement(gltest::shininess(), core::ShadingMode::Phong, "shininess"); }
TEST(GlAgreement, GouraudMatchesRayOnShininess) { expectAgreement(gltest::shininess(), core::ShadingMode::Gouraud, "shininess"); }
TEST(GlAgreement, FlatMatchesRayOnShininess) { expectAgreement(gltest::shininess(), core::ShadingMode::Flat, "shininess"); }

TEST(GlAgreement, BlinnPhongMatchesRay) {
    core::Scene s = gltest::allLights();
    s.specularModel = core::SpecularModel::BlinnPhong;
    expectAgreement(s, core::ShadingMode::Phong, "all-lights blinn-phong");
}

TEST(GlAgreement, OneSidedMatchesRay) {
    core::Scene s = gltest::allLights();
    s.twoSided = false;
    s.camera.eye = {0, -1.2f, 4}; // below the plane: its back faces are shaded with their normal as is
    expectAgreement(s, core::ShadingMode::Phong, "one-sided");
    expectAgreement(s, core::ShadingMode::Gouraud, "one-sided");
}

// Hundreds of lights: no cap in the shader, every one reaches the image.
TEST(GlAgreement, ManyLightsMatchRay) {
    core::Scene s = gltest::allLights(128, 96);
    for (int i = 0; i < 500; ++i) {
        core::Light l;
        l.type = core::LightType::Point;
        float a = float(i) * 0.7f;
        l.position = {3 * std::cos(a), 1.0f + float(i % 7) * 0.3f, 3 * std::sin(a)};
        l.diffuse = l.specular = glm::vec3(0.002f);
        s.lights.push_back(l);
    }
    expectAgreement(s, core::ShadingMode::Phong, "500 lights");
    gl::RenderOptions go;
    go.backend = gl::Backend::Egl;
    core::Frame few = gltest::render(gltest::allLights(128, 96), go);
    core::Frame many = gltest::render(s, go);
    std::vector<char> mask = interiorMask(few, many);
    EXPECT_GT(compareRgb(few.diffuse, many.diffuse, mask).maxAbs, 0.01); // the extra lights count
}

// Coverage: where the object layers differ it is a silhouette band (a different id within 3x3),
// at most 0.01 % of covered pixels, never a hole.
TEST(GlAgreement, ObjectLayersDifferOnlyOnSilhouettes) {
    for (const core::Scene& scene : {gltest::allLights(), gltest::shininess()}) {
        Pair p = renderBoth(scene, core::ShadingMode::Phong);
        const int w = p.ray.width, h = p.ray.height;
        size_t covered = 0, differ = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                size_t i = size_t(y) * w + x;
                covered += p.ray.object[i] != 0 || p.raster.object[i] != 0;
                if (p.ray.object[i] == p.raster.object[i]) continue;
                ++differ;
                bool silhouette = false;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
                        size_t j = size_t(yy) * w + xx;
                        silhouette = silhouette || p.ray.object[j] != p.ray.object[i];
                    }
                EXPECT_TRUE(silhouette) << "object ids differ away from a silhouette at (" << x << ", " << y
                                        << "): ray " << p.ray.object[i] << ", raster " << p.raster.object[i];
            }
        ASSERT_GT(covered, 1000u);
        EXPECT_LE(double(differ), 1e-4 * double(covered)) << differ << " of " << covered << " covered pixels differ";
    }
}

// A shader that ignored the mode would pass the agreement tests with one program; Phong and
// Gouraud must differ clearly on the shininess row (Gouraud loses the sharp highlights).
TEST(GlAgreement, PhongAndGouraudDifferOnShininess) {
    core::Scene s = gltest::shininess();
    gl::RenderOptions go;
    go.backend = gl::Backend::Egl;
    go.shading = core::ShadingMode::Phong;
    core::Frame phong = gltest::render(s, go);
    go.shading = core::ShadingMode::Gouraud;
    core::Frame gouraud = gltest::render(s, go);
    go.shading = core::ShadingMode::Flat;
    core::Frame flat = gltest::render(s, go);
    std::vector<char> mask = interiorMask(phong, gouraud);
    auto pg = compareRgb(phong.color, gouraud.color, mask);
    EXPECT_GT(pg.maxAbs, 0.1) << describe(pg, s.width);
    EXPECT_LT(pg.psnr(), 60.0);
    EXPECT_GT(compareRgb(phong.color, flat.color, mask).maxAbs, 0.05);
}

} // namespace
