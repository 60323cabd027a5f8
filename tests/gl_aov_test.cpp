// The rasterizer's AOV layers: the components add up to the total, background pixels hold the
// scene's background with alpha 0, and depth, normal, object and uv hold the closed-form values
// of a quad facing the camera.
#include <cmath>

#include "gl/render.h"
#include "gl_driver_probe.h"
#include "gl_test_support.h"

namespace {

gl::RenderOptions egl(core::ShadingMode mode) { return gltest::driverOptions(mode); }

TEST(GlAov, ComponentsAddUpToTotal) {
    core::Scene s = gltest::allLights();
    s.materials[0].emission = {0.05f, 0.02f, 0.0f}; // every component non-zero somewhere
    for (auto mode : {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat}) {
        core::Frame f = gltest::render(s, egl(mode));
        size_t lit[4] = {0, 0, 0, 0};
        for (size_t i = 0; i < f.pixelCount(); ++i) {
            if (f.object[i] == 0) continue; // background: the total is the background colour
            glm::vec3 sum = f.emission[i] + f.ambient[i] + f.diffuse[i] + f.specular[i];
            glm::vec3 total(f.color[i]);
            for (int c = 0; c < 3; ++c)
                ASSERT_NEAR(sum[c], total[c], 1e-6f * std::max(1.0f, std::abs(total[c])))
                    << core::toString(mode) << " pixel " << i << " channel " << c;
            lit[0] += f.ambient[i].r > 0;
            lit[1] += f.diffuse[i].r > 0;
            lit[2] += f.specular[i].r > 0;
            lit[3] += f.emission[i].r > 0;
        }
        for (size_t n : lit) EXPECT_GT(n, 100u) << core::toString(mode);
    }
}

TEST(GlAov, BackgroundPixels) {
    core::Scene s = gltest::allLights();
    s.camera.target = {0, 6, 0}; // looking over the sphere: the top rows see nothing
    core::Frame f = gltest::render(s, egl(core::ShadingMode::Phong));
    size_t background = 0;
    for (size_t i = 0; i < f.pixelCount(); ++i) {
        if (f.object[i] != 0) {
            EXPECT_EQ(f.color[i].a, 1.0f);
            continue;
        }
        ++background;
        ASSERT_EQ(glm::vec3(f.color[i]), s.background);
        ASSERT_EQ(f.color[i].a, 0.0f);
        ASSERT_EQ(f.ambient[i] + f.diffuse[i] + f.specular[i] + f.emission[i], glm::vec3(0));
        ASSERT_EQ(f.depth[i], 0.0f);
    }
    EXPECT_GT(background, f.pixelCount() / 10);
    EXPECT_EQ(f.object[0], 0u); // row 0 is the top row: sky there
}

// A quad at z = -2 facing a camera at the origin: depth is 2 everywhere, the normal +Z, uv linear
// in screen position (no perspective distortion on a fronto-parallel plane), object id 1; from
// behind, the two-sided rule flips the normal towards the viewer.
TEST(GlAov, QuadFacingTheCameraHasClosedFormLayers) {
    core::Scene s;
    s.width = 128;
    s.height = 96;
    s.camera.eye = {0, 0, 0};
    s.camera.target = {0, 0, -1};
    s.camera.fovy = 60;
    core::Material m;
    s.materials = {m};
    const glm::vec3 corners[4] = {{-1, 1, -2}, {1, 1, -2}, {-1, -1, -2}, {1, -1, -2}};
    const glm::vec2 uvs[4] = {{0, 1}, {1, 1}, {0, 0}, {1, 0}};
    core::Object quad;
    quad.mesh = core::makeQuad(corners, uvs);
    quad.mesh.materials.assign(2, 0);
    quad.material = 0;
    s.objects = {quad};
    s.lights = {gltest::ambientLight(glm::vec3(0.5f))};
    for (auto mode : {core::ShadingMode::Phong, core::ShadingMode::Flat, core::ShadingMode::Gouraud}) {
        core::Frame f = gltest::render(s, egl(mode));
        // The quad spans x, y in [-1, 1] at depth 2: NDC +-1 / (2 tan 30 deg * aspect...) -> pixels.
        double halfH = 2.0 * std::tan(glm::radians(30.0)), halfW = halfH * 128.0 / 96.0;
        size_t inside = 0;
        for (int y = 0; y < f.height; ++y)
            for (int x = 0; x < f.width; ++x) {
                size_t i = size_t(y) * f.width + x;
                double wx = (2.0 * (x + 0.5) / f.width - 1.0) * halfW, wy = (1.0 - 2.0 * (y + 0.5) / f.height) * halfH;
                bool in = std::abs(wx) < 0.99 && std::abs(wy) < 0.99, out = std::abs(wx) > 1.01 || std::abs(wy) > 1.01;
                if (out) {
                    ASSERT_EQ(f.object[i], 0u) << x << "," << y;
                }
                if (!in) continue;
                ++inside;
                ASSERT_EQ(f.object[i], 1u) << x << "," << y;
                EXPECT_NEAR(f.depth[i], 2.0f, 1e-5f);
                EXPECT_NEAR(f.normal[i].z, 1.0f, 1e-6f);
                EXPECT_NEAR(f.uv[i].x, (wx + 1) / 2, 1e-5);
                EXPECT_NEAR(f.uv[i].y, (wy + 1) / 2, 1e-5);
                EXPECT_NEAR(f.color[i].r, 0.5f * 0.8f, 1e-6f); // ka (= kd 0.8) * Ia
            }
        EXPECT_GT(inside, 1000u);
    }
    // From behind (eye at z = -4 looking at +z): back faces, shaded with the flipped normal.
    s.camera.eye = {0, 0, -4};
    s.camera.target = {0, 0, 0};
    core::Frame back = gltest::render(s, egl(core::ShadingMode::Phong));
    size_t centre = size_t(back.height / 2) * back.width + back.width / 2;
    EXPECT_EQ(back.object[centre], 1u);
    EXPECT_NEAR(back.normal[centre].z, -1.0f, 1e-6f);
    EXPECT_NEAR(back.depth[centre], 2.0f, 1e-5f);
}

// One object with two materials on alternate triangles: one draw per material, and the flat
// face normals still belong to the right triangles (the unindexed flat arrays follow the draws).
TEST(GlAov, PerTriangleMaterialsAndFaceNormals) {
    core::Scene s;
    s.width = 96;
    s.height = 96;
    s.camera.eye = {0, 0, 3};
    core::Material a, b;
    a.ambient = {1, 0, 0};
    b.ambient = {0, 0, 1};
    s.materials = {a, b};
    core::Object fan;
    core::Mesh& m = fan.mesh;
    // A pyramid seen from above its apex: eight triangles with different face normals.
    m.positions.push_back({0, 0, 0.5f});
    for (int k = 0; k < 8; ++k) {
        float t = float(k) * glm::pi<float>() / 4;
        m.positions.push_back({std::cos(t), std::sin(t), 0});
    }
    for (uint32_t k = 0; k < 8; ++k) {
        m.triangles.push_back({0, 1 + k, 1 + (k + 1) % 8});
        m.materials.push_back(k % 2);
    }
    m.normals.assign(m.positions.size(), glm::vec3(0, 0, 1));
    m.uvs.assign(m.positions.size(), glm::vec2(0));
    core::computeFaceNormals(m);
    s.objects = {fan};
    s.lights = {gltest::ambientLight(glm::vec3(1))};
    core::Frame f = gltest::render(s, egl(core::ShadingMode::Flat));
    int hits[8] = {};
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            size_t i = size_t(y) * f.width + x;
            if (f.object[i] != 1) continue;
            // Which triangle: by the angle of the pixel's direction around the apex.
            glm::vec2 p(float(x) + 0.5f - 48.0f, 48.0f - float(y) - 0.5f);
            if (glm::length(p) < 8) continue;
            float ang = std::atan2(p.y, p.x);
            if (ang < 0) ang += 2 * glm::pi<float>();
            float sector = ang / (glm::pi<float>() / 4);
            if (std::abs(sector - std::round(sector)) < 0.15f) continue; // near an edge
            int k = int(sector) % 8;
            ++hits[k];
            ASSERT_EQ(glm::vec3(f.color[i]), k % 2 ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0)) << "triangle " << k;
            for (int c = 0; c < 3; ++c) ASSERT_NEAR(f.normal[i][c], m.faceNormals[size_t(k)][c], 1e-6f) << "triangle " << k;
        }
    for (int k = 0; k < 8; ++k) EXPECT_GT(hits[k], 20) << "triangle " << k;
}

TEST(GlAov, MultisamplingSmoothsEdgesAndKeepsIds) {
    core::Scene s = gltest::allLights(128, 96);
    gl::RenderOptions o = egl(core::ShadingMode::Phong);
    core::Frame one = gltest::render(s, o);
    o.msaa = 4;
    // The float layers and the integer ids share one multisampled framebuffer, so the sample count
    // is bounded by GL_MAX_SAMPLES and GL_MAX_INTEGER_SAMPLES. A driver with fewer than 4 (softpipe
    // has 1, under GL 3.3's minimum of 4 for GL_MAX_SAMPLES) must refuse --msaa 4 in one line.
    const int samples = gltest::maxSamples();
    if (samples < 4) {
        try {
            gltest::render(s, o);
            FAIL() << "--msaa 4 accepted by a driver with " << samples << " samples";
        } catch (const core::Error& e) {
            EXPECT_EQ(e.exitCode(), core::kExitBadInput) << e.what();
            EXPECT_NE(std::string(e.what()).find("at most " + std::to_string(samples) + " samples"), std::string::npos)
                << e.what();
        }
        return;
    }
    core::Frame four = gltest::render(s, o);
    size_t partial = 0;
    for (size_t i = 0; i < four.pixelCount(); ++i) {
        partial += four.color[i].a > 0.0f && four.color[i].a < 1.0f; // coverage blended on edges
        ASSERT_LE(four.object[i], s.objects.size());                  // ids are one sample's, never averaged
    }
    EXPECT_GT(partial, 20u);
    size_t same = 0;
    for (size_t i = 0; i < one.pixelCount(); ++i) same += one.object[i] == four.object[i];
    EXPECT_GT(same, one.pixelCount() * 95 / 100);
}

TEST(GlAov, RejectsBadOptionsWithExit2) {
    core::Scene s = gltest::allLights(32, 24);
    gl::RenderOptions o = egl(core::ShadingMode::Exact);
    try {
        gltest::render(s, o);
        FAIL() << "exact accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("exact"), std::string::npos);
    }
    o = egl(core::ShadingMode::Phong);
    o.msaa = 0;
    EXPECT_THROW(gltest::render(s, o), core::Error);
    o.msaa = 1000;
    EXPECT_THROW(gltest::render(s, o), core::Error);
}

} // namespace
