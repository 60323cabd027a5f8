// `exact` on analytic spheres against the closed form computed here in double precision:
// ray-ellipsoid intersection and the shading model written again from the spec.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "rt/render.h"
#include "rt_reference.h"

namespace {

using rtref::DRay;

struct ExactCase {
    std::string name;
    core::LightType light;
    core::SpecularModel model;
};

core::Scene caseScene(const ExactCase& c, const glm::mat4& worldFromObject) {
    core::Scene s = rtref::baseScene(96, 80);
    s.specularModel = c.model;
    switch (c.light) {
    case core::LightType::Ambient: s.lights.push_back(rtref::ambientLight({0.2f, 0.1f, 0.05f})); break;
    case core::LightType::Point: s.lights.push_back(rtref::pointLight({2, 3, 4})); break;
    case core::LightType::Spot: s.lights.push_back(rtref::spotLight({0.5f, 0.5f, 4}, {0, 0, 0}, 6, 14, 2)); break;
    case core::LightType::Distant: s.lights.push_back(rtref::distantLight({-1, -1, -1})); break;
    }
    s.objects.push_back(rtref::sphereObject(worldFromObject));
    return s;
}

// Max |ray - reference| over the pixels whose four corner rays all hit the sphere (away from the
// silhouette); also counts them, so that a test cannot pass on an empty set.
double maxError(const core::Scene& s, const core::Frame& f, int& counted) {
    const core::AnalyticSphere& sph = *s.objects[0].sphere;
    const core::Material& m = s.materials[0];
    double worst = 0;
    counted = 0;
    for (int y = 0; y < s.height; ++y) {
        for (int x = 0; x < s.width; ++x) {
            bool interior = true;
            for (int c = 0; c < 4 && interior; ++c)
                interior = rtref::hitSphere(sph, rtref::cameraRay(s.camera, s.width, s.height, x + (c & 1), y + (c >> 1)))
                               .has_value();
            if (!interior) continue;
            DRay r = rtref::cameraRay(s.camera, s.width, s.height, x + 0.5, y + 0.5);
            double t = *rtref::hitSphere(sph, r);
            glm::dvec3 P = r.o + t * r.d;
            glm::dvec3 N = rtref::sphereNormal(sph, P);
            glm::dvec3 V = glm::normalize(r.o - P);
            if (glm::dot(N, V) < 0) N = -N;
            glm::dvec3 ref = rtref::shadeRef(s, m, P, N, V).total();
            glm::vec4 got = f.color[size_t(y) * s.width + x];
            EXPECT_EQ(got.a, 1.0f);
            for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(got[k]) - ref[k]));
            ++counted;
        }
    }
    return worst;
}

class ExactSphere : public ::testing::TestWithParam<ExactCase> {};

TEST_P(ExactSphere, MatchesClosedFormAwayFromSilhouettes) {
    core::Scene s = caseScene(GetParam(), glm::mat4(1));
    rt::RenderOptions opt;
    opt.shading = core::ShadingMode::Exact;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    int counted = 0;
    double err = maxError(s, f, counted);
    EXPECT_GT(counted, 1200);
    EXPECT_LE(err, 1e-4) << "over " << counted << " interior pixels";
    RecordProperty("max_abs_error", std::to_string(err));
}

TEST_P(ExactSphere, EllipsoidThroughWorldFromObject) {
    glm::mat4 m = glm::translate(glm::mat4(1), glm::vec3(0.2f, -0.1f, 0.3f)) *
                  glm::rotate(glm::mat4(1), glm::radians(35.0f), glm::normalize(glm::vec3(1, 2, 0.5f))) *
                  glm::scale(glm::mat4(1), glm::vec3(1.3f, 0.7f, 0.9f));
    core::Scene s = caseScene(GetParam(), m);
    rt::RenderOptions opt;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    int counted = 0;
    double err = maxError(s, f, counted);
    EXPECT_GT(counted, 800);
    EXPECT_LE(err, 1e-4) << "over " << counted << " interior pixels";
    RecordProperty("max_abs_error", std::to_string(err));
}

INSTANTIATE_TEST_SUITE_P(
    LightsAndModels, ExactSphere,
    ::testing::Values(ExactCase{"AmbientPhong", core::LightType::Ambient, core::SpecularModel::Phong},
                      ExactCase{"AmbientBlinn", core::LightType::Ambient, core::SpecularModel::BlinnPhong},
                      ExactCase{"PointPhong", core::LightType::Point, core::SpecularModel::Phong},
                      ExactCase{"PointBlinn", core::LightType::Point, core::SpecularModel::BlinnPhong},
                      ExactCase{"SpotPhong", core::LightType::Spot, core::SpecularModel::Phong},
                      ExactCase{"SpotBlinn", core::LightType::Spot, core::SpecularModel::BlinnPhong},
                      ExactCase{"DistantPhong", core::LightType::Distant, core::SpecularModel::Phong},
                      ExactCase{"DistantBlinn", core::LightType::Distant, core::SpecularModel::BlinnPhong}),
    [](const auto& info) { return info.param.name; });

// The spot case must actually show its cone: lit inside, dark (ambient only: none here) outside.
TEST(ExactSphere, SpotConeIsVisible) {
    core::Scene s = caseScene({"Spot", core::LightType::Spot, core::SpecularModel::Phong}, glm::mat4(1));
    s.materials[0].emission = glm::vec3(0);
    rt::RenderOptions opt;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    int lit = 0, dark = 0;
    for (size_t i = 0; i < f.pixelCount(); ++i) {
        if (f.object[i] != 1) continue;
        (glm::length(glm::vec3(f.color[i])) > 0.05f ? lit : dark)++;
    }
    EXPECT_GT(lit, 50);
    EXPECT_GT(dark, 200);
}

// A sphere cut by the near plane shows its inside (far root), as GL clipping does.
TEST(ExactSphere, NearPlaneCutShowsInside) {
    core::Scene s = rtref::baseScene(32, 32);
    s.lights.push_back(rtref::ambientLight({1, 1, 1}));
    s.camera.eye = {0, 0, 1.5f};
    s.camera.near = 1.0f; // the plane z = 0.5 cuts the unit sphere
    s.objects.push_back(rtref::sphereObject(glm::mat4(1)));
    rt::RenderOptions opt;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    size_t centre = size_t(16) * 32 + 16;
    DRay r = rtref::cameraRay(s.camera, 32, 32, 16.5, 16.5);
    double t = *rtref::hitSphere(*s.objects[0].sphere, r);
    EXPECT_NEAR(f.depth[centre], t * glm::dot(r.d, glm::dvec3(0, 0, -1)), 1e-5);
    EXPECT_GT(f.depth[centre], 2.0f); // the back of the sphere, beyond the cut
    EXPECT_GT(f.normal[centre].z, 0.99f); // flipped to face the viewer (two-sided)
}

} // namespace
