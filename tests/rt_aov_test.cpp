// AOVs: the four components add up to the total; object, depth, normal and uv are right on a
// scene whose answers are known in closed form; background pixels; --spp and the layers.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "core/error.h"
#include "rt/render.h"
#include "rt_reference.h"

namespace {

core::Scene twoSpheres(int w, int h) {
    core::Scene s = rtref::baseScene(w, h);
    s.lights.push_back(rtref::ambientLight({0.1f, 0.1f, 0.1f}));
    s.lights.push_back(rtref::pointLight({2, 3, 4}));
    s.lights.push_back(rtref::spotLight({0, 0, 4}, {0, 0, 0}, 10, 25, 1));
    s.lights.push_back(rtref::distantLight({-1, -1, -1}));
    s.objects.push_back(rtref::sphereObject(glm::translate(glm::mat4(1), glm::vec3(-1.2f, 0, 0)) *
                                            glm::scale(glm::mat4(1), glm::vec3(0.8f))));
    s.objects.push_back(rtref::sphereObject(glm::translate(glm::mat4(1), glm::vec3(1.2f, 0, -1)), 48, 24));
    return s;
}

void expectComponentsAddUp(const core::Frame& f) {
    int covered = 0;
    for (size_t i = 0; i < f.pixelCount(); ++i) {
        glm::vec3 sum = f.emission[i] + f.ambient[i] + f.diffuse[i] + f.specular[i];
        if (f.color[i].a == 0.0f) {
            EXPECT_EQ(glm::vec3(0), sum) << "background pixel " << i;
            continue;
        }
        ++covered;
        for (int k = 0; k < 3; ++k)
            ASSERT_LE(std::abs(sum[k] - f.color[i][k]), 1e-6f * std::max(1.0f, std::abs(f.color[i][k])))
                << "pixel " << i << " channel " << k;
    }
    EXPECT_GT(covered, 500);
}

TEST(RayAov, ComponentsAddUpInEveryMode) {
    core::Scene s = twoSpheres(120, 90);
    for (core::ShadingMode mode : {core::ShadingMode::Exact, core::ShadingMode::Phong, core::ShadingMode::Gouraud,
                                   core::ShadingMode::Flat}) {
        SCOPED_TRACE(core::toString(mode));
        rt::RenderOptions opt;
        opt.shading = mode;
        opt.progress = false;
        expectComponentsAddUp(rt::render(s, opt));
    }
}

TEST(RayAov, ObjectDepthNormalUvOnAKnownScene) {
    const int w = 120, h = 90;
    core::Scene s = twoSpheres(w, h);
    rt::RenderOptions opt;
    opt.progress = false;
    rt::RenderStats stats;
    core::Frame f = rt::render(s, opt, &stats);
    ASSERT_EQ(f.width, w);
    ASSERT_EQ(f.height, h);
    EXPECT_EQ(stats.rays, uint64_t(w) * h);
    int seen[3] = {0, 0, 0};
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y) * w + x;
            rtref::DRay r = rtref::cameraRay(s.camera, w, h, x + 0.5, y + 0.5);
            // The nearest of the two ellipsoids, independently.
            int best = 0;
            double bestT = 1e30;
            for (int o = 0; o < 2; ++o) {
                auto t = rtref::hitSphere(*s.objects[size_t(o)].sphere, r);
                if (t && *t < bestT) bestT = *t, best = o + 1;
            }
            // Pixels next to a silhouette may go either way; skip where the 4 corners disagree.
            bool stable = true;
            for (int c = 0; c < 4; ++c) {
                rtref::DRay rc = rtref::cameraRay(s.camera, w, h, x + (c & 1), y + (c >> 1));
                int bc = 0;
                double tc = 1e30;
                for (int o = 0; o < 2; ++o) {
                    auto t = rtref::hitSphere(*s.objects[size_t(o)].sphere, rc);
                    if (t && *t < tc) tc = *t, bc = o + 1;
                }
                stable = stable && bc == best;
            }
            if (!stable) continue;
            ++seen[best];
            ASSERT_EQ(f.object[i], uint32_t(best)) << x << "," << y;
            if (best == 0) {
                EXPECT_EQ(f.color[i], glm::vec4(s.background, 0.0f));
                EXPECT_EQ(f.depth[i], 0.0f);
                EXPECT_EQ(f.normal[i], glm::vec3(0));
                continue;
            }
            EXPECT_EQ(f.color[i].a, 1.0f);
            const core::AnalyticSphere& sph = *s.objects[size_t(best - 1)].sphere;
            glm::dvec3 P = r.o + bestT * r.d;
            double depth = glm::dot(P - r.o, glm::dvec3(0, 0, -1)); // camera looks down -Z
            EXPECT_NEAR(f.depth[i], depth, 1e-5 * depth);
            glm::dvec3 N = rtref::sphereNormal(sph, P);
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.normal[i][k], N[k], 1e-5);
            glm::dvec3 q = glm::dvec3(glm::inverse(glm::dmat4(sph.worldFromObject)) * glm::dvec4(P, 1));
            double sRef = std::atan2(-q.z, q.x) / (2 * M_PI);
            if (sRef < 0) sRef += 1;
            double tRef = 1 - std::acos(std::clamp(glm::normalize(q).y, -1.0, 1.0)) / M_PI;
            if (std::abs(sRef - 0.5) < 0.49) { // away from the seam
                EXPECT_NEAR(f.uv[i].x, sRef, 1e-5);
            }
            EXPECT_NEAR(f.uv[i].y, tRef, 1e-5);
        }
    }
    EXPECT_GT(seen[0], 1000);
    EXPECT_GT(seen[1], 500);
    EXPECT_GT(seen[2], 500);
}

TEST(RayAov, SupersamplingKeepsCentreSampleForObjectAndAveragesColour) {
    core::Scene s = twoSpheres(64, 48);
    rt::RenderOptions one;
    one.progress = false;
    core::Frame f1 = rt::render(s, one);
    for (int spp : {4, 9}) {
        SCOPED_TRACE(spp);
        rt::RenderOptions opt = one;
        opt.spp = spp;
        rt::RenderStats stats;
        core::Frame f = rt::render(s, opt, &stats);
        // Even grids trace one more packet for the centre layers.
        uint64_t expected = uint64_t(64) * 48 * (spp + (spp % 2 == 0 ? 1 : 0));
        EXPECT_EQ(stats.rays, expected);
        int partial = 0;
        for (size_t i = 0; i < f.pixelCount(); ++i) {
            EXPECT_EQ(f.object[i], f1.object[i]);
            EXPECT_EQ(f.depth[i], f1.depth[i]);
            float a = f.color[i].a;
            EXPECT_GE(a, 0.0f);
            EXPECT_LE(a, 1.0f);
            if (a > 0 && a < 1) ++partial;
            if (a == 1.0f && f1.color[i].a == 1.0f) {
                // Interior: the box filter of a smooth image stays close to the centre sample.
                for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.color[i][k], f1.color[i][k], 0.08f);
            }
        }
        EXPECT_GT(partial, 20); // anti-aliased silhouettes
    }
}

TEST(RayAov, ColourOnlyMatchesFullRender) {
    core::Scene s = twoSpheres(40, 30);
    rt::RenderOptions opt;
    opt.progress = false;
    core::Frame full = rt::render(s, opt);
    opt.allLayers = false;
    core::Frame colour = rt::render(s, opt);
    ASSERT_EQ(colour.color.size(), full.color.size());
    EXPECT_TRUE(colour.depth.empty());
    for (size_t i = 0; i < full.pixelCount(); ++i) EXPECT_EQ(colour.color[i], full.color[i]);
}

TEST(RayAov, RejectsBadOptions) {
    core::Scene s = twoSpheres(8, 8);
    rt::RenderOptions opt;
    opt.progress = false;
    for (int spp : {0, 2, 3, 1025, 2000}) {
        opt.spp = spp;
        try {
            rt::render(s, opt);
            ADD_FAILURE() << "spp " << spp << " accepted";
        } catch (const core::Error& e) {
            EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        }
    }
    opt.spp = 1;
    s.width = 0;
    EXPECT_THROW(rt::render(s, opt), core::Error);
}

TEST(RayAov, ShadowsDarkenOnlyWhereBlocked) {
    // A small sphere between a point light and a large one: with shadows, the large sphere loses
    // the point light's contribution behind the small one; everything else is unchanged.
    core::Scene s = rtref::baseScene(64, 64);
    s.lights.push_back(rtref::ambientLight({0.05f, 0.05f, 0.05f}));
    s.lights.push_back(rtref::pointLight({3, 0, 5}, {1, 0, 0}));
    s.objects.push_back(rtref::sphereObject(glm::mat4(1)));
    s.objects.push_back(rtref::sphereObject(glm::translate(glm::mat4(1), glm::vec3(1.75f, 0.0f, 2.93f)) *
                                            glm::scale(glm::mat4(1), glm::vec3(0.2f))));
    rt::RenderOptions opt;
    opt.progress = false;
    core::Frame plain = rt::render(s, opt);
    opt.shadows = true;
    rt::RenderStats stats;
    core::Frame shadowed = rt::render(s, opt, &stats);
    EXPECT_GT(stats.shadowRays, 0u);
    int darker = 0;
    for (size_t i = 0; i < plain.pixelCount(); ++i) {
        ASSERT_LE(shadowed.diffuse[i].r, plain.diffuse[i].r + 1e-7f);
        EXPECT_EQ(shadowed.ambient[i], plain.ambient[i]);
        if (plain.object[i] == 1 && shadowed.diffuse[i].r < 0.5f * plain.diffuse[i].r) ++darker;
    }
    EXPECT_GT(darker, 5);
}

} // namespace
