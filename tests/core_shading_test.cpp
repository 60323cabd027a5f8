// The shading model of docs/shading-model.md against values worked out by hand: geometry is chosen
// so that the cosines are 3-4-5 triangle ratios, and each expected number is written from the
// spec's equations, not from core::shade.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/shading.h"

using core::Light;
using core::LightType;
using core::SpecularModel;
using core::SurfacePoint;

namespace {

constexpr float kTol = 1e-6f;

void expectVec(const glm::vec3& got, const glm::vec3& want, const char* what, float tol = kTol) {
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[c], want[c], tol) << what << " channel " << c;
}

// A point at the origin on the plane z = 0 facing +z, viewed from straight above.
SurfacePoint originPoint() {
    SurfacePoint p;
    p.position = glm::vec3(0);
    p.normal = glm::vec3(0, 0, 1);
    p.toEye = glm::vec3(0, 0, 1);
    p.ka = glm::vec3(0.2f, 0.4f, 0.6f);
    p.kd = glm::vec3(0.6f, 0.3f, 0.9f);
    p.ks = glm::vec3(0.5f, 0.25f, 1.0f);
    p.ke = glm::vec3(0);
    p.shininess = 2;
    return p;
}

Light pointLight(glm::vec3 pos, glm::vec3 att = {1, 0, 0}) {
    Light l;
    l.type = LightType::Point;
    l.position = pos;
    l.diffuse = glm::vec3(1);
    l.specular = glm::vec3(1);
    l.attenuation = att;
    core::finalizeLight(l);
    return l;
}

Light distantLight(glm::vec3 dir) {
    Light l;
    l.type = LightType::Distant;
    l.direction = dir;
    l.diffuse = glm::vec3(1);
    l.specular = glm::vec3(1);
    core::finalizeLight(l);
    return l;
}

// A spot 4 above the origin pointing straight down. A point (x, 0, 0) sees it at c = 4 / sqrt(16 + x^2).
Light spotLight(float inner, float outer, float exponent = 0) {
    Light l;
    l.type = LightType::Spot;
    l.position = glm::vec3(0, 0, 4);
    l.direction = glm::vec3(0, 0, -7); // unnormalized on purpose: finalizeLight normalizes it
    l.innerAngle = inner;
    l.outerAngle = outer;
    l.exponent = exponent;
    l.diffuse = glm::vec3(1);
    l.specular = glm::vec3(1);
    core::finalizeLight(l);
    return l;
}

core::Components shadeOne(const Light& l, SpecularModel m, const SurfacePoint& p) {
    return core::shade(std::vector<Light>{l}, m, p);
}

} // namespace

TEST(Shading, AmbientLightsAddKaTimesIa) {
    SurfacePoint p = originPoint();
    Light a1, a2;
    a1.type = a2.type = LightType::Ambient;
    a1.color = glm::vec3(0.5f, 0.5f, 1.0f);
    a2.color = glm::vec3(0.25f, 0.0f, 0.5f);
    auto c = core::shade(std::vector<Light>{a1, a2}, SpecularModel::Phong, p);
    expectVec(c.ambient, {0.2f * 0.75f, 0.4f * 0.5f, 0.6f * 1.5f}, "ambient");
    expectVec(c.diffuse, glm::vec3(0), "diffuse");
    expectVec(c.specular, glm::vec3(0), "specular");
    // Ambient does not depend on the normal or the viewer.
    p.normal = glm::vec3(0, 0, -1);
    p.toEye = glm::vec3(1, 0, 0);
    auto c2 = core::shade(std::vector<Light>{a1, a2}, SpecularModel::BlinnPhong, p);
    EXPECT_EQ(c2.ambient, c.ambient);
}

TEST(Shading, EmissionAlwaysAdded) {
    SurfacePoint p = originPoint();
    p.ke = glm::vec3(0.3f, 2.0f, 0.0f);
    auto none = core::shade(std::vector<Light>{}, SpecularModel::Phong, p);
    EXPECT_EQ(none.emission, p.ke);
    EXPECT_EQ(none.total(), p.ke);
    p.normal = -p.normal; // facing away from everything: still emits
    auto lit = shadeOne(pointLight({0, 0, 2}), SpecularModel::Phong, p);
    EXPECT_EQ(lit.emission, p.ke);
}

TEST(Shading, PointLightOverheadWithAttenuation) {
    SurfacePoint p = originPoint();
    // d = 2, att = 1 / (1 + 0.5 * 2 + 0.25 * 4) = 1/3; L = N = V so N.L = 1 and R.V = N.H = 1.
    Light l = pointLight({0, 0, 2}, {1, 0.5f, 0.25f});
    for (SpecularModel m : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
        auto c = shadeOne(l, m, p);
        expectVec(c.diffuse, p.kd / 3.0f, "diffuse");
        expectVec(c.specular, p.ks / 3.0f, "specular");
        expectVec(c.ambient, glm::vec3(0), "ambient");
    }
}

TEST(Shading, PointLightAtAnAngleBothSpecularModels) {
    SurfacePoint p = originPoint();
    // Light at (3, 0, 4): d = 5, L = (0.6, 0, 0.8), N.L = 0.8; att = 1 / (1 + 0.04 * 25) = 0.5.
    Light l = pointLight({3, 0, 4}, {1, 0, 0.04f});
    l.diffuse = glm::vec3(1.0f, 0.5f, 0.25f);
    l.specular = glm::vec3(2.0f, 1.0f, 0.5f);
    p.shininess = 2;
    auto phong = shadeOne(l, SpecularModel::Phong, p);
    expectVec(phong.diffuse, p.kd * l.diffuse * 0.8f * 0.5f, "diffuse");
    // R = 2 (0.8) N - L = (-0.6, 0, 0.8); R.V = 0.8; 0.8^2 = 0.64.
    expectVec(phong.specular, p.ks * l.specular * 0.64f * 0.5f, "phong specular");
    // H = normalize(L + V) = (0.6, 0, 1.8) / sqrt(3.6); N.H = 3 / sqrt(10); (N.H)^2 = 0.9.
    auto blinn = shadeOne(l, SpecularModel::BlinnPhong, p);
    expectVec(blinn.diffuse, phong.diffuse, "diffuse is model independent");
    expectVec(blinn.specular, p.ks * l.specular * 0.9f * 0.5f, "blinn specular");
}

TEST(Shading, AttenuationCoefficientsSeparately) {
    SurfacePoint p = originPoint();
    p.kd = glm::vec3(1);
    p.ks = glm::vec3(0);
    // Light 4 overhead: N.L = 1, so diffuse = att.
    EXPECT_NEAR(shadeOne(pointLight({0, 0, 4}, {2, 0, 0}), SpecularModel::Phong, p).diffuse.x, 0.5f, kTol);
    EXPECT_NEAR(shadeOne(pointLight({0, 0, 4}, {0, 1, 0}), SpecularModel::Phong, p).diffuse.x, 0.25f, kTol);
    EXPECT_NEAR(shadeOne(pointLight({0, 0, 4}, {0, 0, 1}), SpecularModel::Phong, p).diffuse.x, 1.0f / 16,
                kTol);
    EXPECT_NEAR(shadeOne(pointLight({0, 0, 4}, {1, 0.09f, 0.032f}), SpecularModel::Phong, p).diffuse.x,
                1.0f / (1 + 0.36f + 0.512f), kTol);
    glm::vec3 L;
    EXPECT_NEAR(core::lightFactor(pointLight({0, 3, 4}, {0, 0, 1}), glm::vec3(0), L), 1.0f / 25, kTol);
    expectVec(L, {0, 0.6f, 0.8f}, "L");
}

TEST(Shading, SpotInsideFalloffOutside) {
    SurfacePoint p = originPoint();
    p.kd = glm::vec3(1);
    p.ks = glm::vec3(0);
    const float ci = std::cos(glm::radians(30.0f)), co = std::cos(glm::radians(40.0f));
    Light l = spotLight(30, 40);
    expectVec(l.direction, {0, 0, -1}, "normalized direction");
    // Inside (on the axis): spot = 1, N.L = 1.
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 1.0f, kTol);
    // At x = 3: c = 0.8 (36.87 degrees), between the cones; N.L = 0.8.
    p.position = glm::vec3(3, 0, 0);
    const float falloff = (0.8f - co) / (ci - co);
    EXPECT_GT(falloff, 0.0f);
    EXPECT_LT(falloff, 1.0f);
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 0.8f * falloff, kTol);
    EXPECT_NEAR(core::spotFactor(l, 0.8f), falloff, kTol);
    // At x = 4: 45 degrees, outside the outer cone: nothing, diffuse or specular.
    p.position = glm::vec3(4, 0, 0);
    p.ks = glm::vec3(1);
    auto out = shadeOne(l, SpecularModel::Phong, p);
    EXPECT_EQ(out.diffuse, glm::vec3(0));
    EXPECT_EQ(out.specular, glm::vec3(0));
    EXPECT_EQ(core::spotFactor(l, std::cos(glm::radians(40.5f))), 0.0f);
    EXPECT_EQ(core::spotFactor(l, std::cos(glm::radians(29.5f))), 1.0f);
}

TEST(Shading, SpotExponentMultipliesCosinePower) {
    SurfacePoint p = originPoint();
    p.kd = glm::vec3(1);
    p.ks = glm::vec3(0);
    p.position = glm::vec3(3, 0, 0); // c = 0.8
    const float ci = std::cos(glm::radians(30.0f)), co = std::cos(glm::radians(40.0f));
    Light l = spotLight(30, 40, 2);
    EXPECT_NEAR(core::spotFactor(l, 0.8f), (0.8f - co) / (ci - co) * 0.64f, kTol);
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 0.8f * (0.8f - co) / (ci - co) * 0.64f, kTol);
    // Inside the inner cone the exponent still applies: spot = 1 * c^e.
    Light wide = spotLight(60, 70, 3);
    EXPECT_NEAR(core::spotFactor(wide, 0.8f), 0.512f, kTol);
    // On the axis c = 1, so any exponent leaves 1.
    EXPECT_NEAR(core::spotFactor(wide, 1.0f), 1.0f, kTol);
}

TEST(Shading, SpotInnerEqualsOuterIsAHardCone) {
    Light l = spotLight(40, 40);
    const float co = std::cos(glm::radians(40.0f));
    EXPECT_EQ(core::spotFactor(l, co), 1.0f); // c >= ci: 1, no division by ci - co = 0
    EXPECT_EQ(core::spotFactor(l, 0.8f), 1.0f);
    EXPECT_EQ(core::spotFactor(l, std::nextafter(co, 0.0f)), 0.0f);
    SurfacePoint p = originPoint();
    p.kd = glm::vec3(1);
    p.position = glm::vec3(3, 0, 0);
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 0.8f, kTol);
    p.position = glm::vec3(4, 0, 0);
    EXPECT_EQ(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 0.0f);
    // Zero-angle spot: only the exact axis.
    Light pin = spotLight(0, 0);
    EXPECT_EQ(core::spotFactor(pin, 1.0f), 1.0f);
    EXPECT_EQ(core::spotFactor(pin, 0.999f), 0.0f);
}

TEST(Shading, DistantLightIndependentOfDistance) {
    SurfacePoint p = originPoint();
    p.normal = glm::vec3(0, 1, 0);
    p.kd = glm::vec3(1);
    p.ks = glm::vec3(1);
    p.shininess = 4;
    // Travelling along (-1, -1, 0): L = (1, 1, 0) / sqrt 2, N.L = 1 / sqrt 2.
    Light l = distantLight({-1, -1, 0});
    const float r = 1.0f / std::sqrt(2.0f);
    // Viewer straight above: Phong R = (-r, r, 0), R.V = r, r^4 = 0.25.
    p.toEye = glm::vec3(0, 1, 0);
    auto phong = shadeOne(l, SpecularModel::Phong, p);
    expectVec(phong.diffuse, glm::vec3(r), "diffuse");
    expectVec(phong.specular, glm::vec3(0.25f), "phong");
    // Blinn: H = normalize((r, 1 + r, 0)) is 22.5 degrees from N: cos(pi/8)^4.
    auto blinn = shadeOne(l, SpecularModel::BlinnPhong, p);
    const float c8 = std::cos(float(M_PI) / 8);
    expectVec(blinn.specular, glm::vec3(c8 * c8 * c8 * c8), "blinn");
    // In the mirror direction both models peak at 1 whatever the shininess.
    p.toEye = glm::vec3(-r, r, 0);
    p.shininess = 200;
    expectVec(shadeOne(l, SpecularModel::Phong, p).specular, glm::vec3(1), "phong mirror", 1e-4f);
    expectVec(shadeOne(l, SpecularModel::BlinnPhong, p).specular, glm::vec3(1), "blinn mirror", 1e-4f);
    // Far away: the same numbers.
    SurfacePoint far = p;
    far.position = glm::vec3(1e4f, -3e3f, 42);
    EXPECT_EQ(shadeOne(l, SpecularModel::Phong, far).diffuse, shadeOne(l, SpecularModel::Phong, p).diffuse);
}

TEST(Shading, NoLightFromBehindTheSurface) {
    SurfacePoint p = originPoint();
    p.shininess = 0;
    // Light below, viewer below: R.V = 1 > 0, but N.L = -1 so no diffuse and no specular.
    p.toEye = glm::vec3(0, 0, -1);
    auto below = shadeOne(pointLight({0, 0, -2}), SpecularModel::Phong, p);
    EXPECT_EQ(below.diffuse, glm::vec3(0));
    EXPECT_EQ(below.specular, glm::vec3(0));
    // Blinn: L = (0.8, 0, -0.6), V = +z gives N.H > 0 although N.L < 0: still nothing.
    p.toEye = glm::vec3(0, 0, 1);
    p.shininess = 8;
    auto blinn = shadeOne(distantLight({-0.8f, 0, 0.6f}), SpecularModel::BlinnPhong, p);
    EXPECT_EQ(blinn.diffuse, glm::vec3(0));
    EXPECT_EQ(blinn.specular, glm::vec3(0));
}

TEST(Shading, LightExactlyAtTheHorizon) {
    SurfacePoint p = originPoint();
    p.shininess = 0;
    // L = (1, 0, 0) is perpendicular to N: N.L = 0 exactly. With V = -L, Phong's base is
    // R.V = dot(-L, V) = 1 > 0 and pow(1, 0) = 1, yet s must be 0 because N.L is not > 0.
    Light l = distantLight({-1, 0, 0});
    p.toEye = glm::vec3(-1, 0, 0);
    for (SpecularModel m : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
        auto c = shadeOne(l, m, p);
        EXPECT_EQ(c.diffuse, glm::vec3(0));
        EXPECT_EQ(c.specular, glm::vec3(0));
    }
    auto point = shadeOne(pointLight({5, 0, 0}), SpecularModel::Phong, p);
    EXPECT_EQ(point.diffuse, glm::vec3(0));
    EXPECT_EQ(point.specular, glm::vec3(0));
}

TEST(Shading, ShininessZeroGivesOneOnlyWhereLitAndFacing) {
    SurfacePoint p = originPoint();
    p.shininess = 0;
    p.ks = glm::vec3(1);
    Light l = distantLight({-0.6f, 0, -0.8f}); // L = (0.6, 0, 0.8)
    // V = +z: R.V = 0.8 > 0 -> pow(0.8, 0) = 1.
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).specular.x, 1.0f, kTol);
    EXPECT_NEAR(shadeOne(l, SpecularModel::BlinnPhong, p).specular.x, 1.0f, kTol);
    // L = N = (0, 0, 1) makes R = (0, 0, 1) exactly; V = (1, 0, 0) gives R.V = 0 exactly:
    // base not > 0 -> 0, never pow(0, 0) = 1.
    Light overhead = distantLight({0, 0, -1});
    p.toEye = glm::vec3(1, 0, 0);
    EXPECT_EQ(shadeOne(overhead, SpecularModel::Phong, p).specular.x, 0.0f);
    // R.V < 0: pow(negative, 0) would be 1; the model says 0.
    p.toEye = glm::vec3(1, 0, 0);
    EXPECT_EQ(shadeOne(l, SpecularModel::Phong, p).specular.x, 0.0f);
}

TEST(Shading, TwoSidedFlip) {
    const glm::vec3 n(0, 0, 1), ng(0, 0, 1e-3f); // Ng of any length, from the winding
    // Viewer in front: unchanged either way.
    EXPECT_EQ(core::orientNormal(n, ng, {0, 0.6f, 0.8f}, true), n);
    EXPECT_EQ(core::orientNormal(n, ng, {0, 0.6f, 0.8f}, false), n);
    // Viewer behind: negated only when two-sided.
    EXPECT_EQ(core::orientNormal(n, ng, {0, 0.6f, -0.8f}, true), -n);
    EXPECT_EQ(core::orientNormal(n, ng, {0, 0.6f, -0.8f}, false), n);
    // The facing test uses Ng, not the (interpolated) shading normal.
    const glm::vec3 tilted = glm::normalize(glm::vec3(0, 1, -0.1f));
    EXPECT_EQ(core::orientNormal(tilted, ng, {0, 0, 1}, true), tilted);
    EXPECT_EQ(core::orientNormal(tilted, ng, {0, 0, -1}, true), -tilted);
    // A back face lit from behind, seen from behind: lit after the flip, dark without it.
    SurfacePoint p = originPoint();
    p.toEye = glm::vec3(0, 0, -1);
    Light l = pointLight({0, 0, -2});
    p.normal = core::orientNormal(n, ng, p.toEye, true);
    EXPECT_NEAR(shadeOne(l, SpecularModel::Phong, p).diffuse.x, p.kd.x, kTol);
    p.normal = core::orientNormal(n, ng, p.toEye, false);
    EXPECT_EQ(shadeOne(l, SpecularModel::Phong, p).diffuse.x, 0.0f);
}

TEST(Shading, ComponentsSumToTotalAndLightsSuperpose) {
    SurfacePoint p = originPoint();
    p.position = glm::vec3(0.3f, -0.2f, 0.1f);
    p.normal = glm::normalize(glm::vec3(0.1f, 0.2f, 1.0f));
    p.toEye = glm::normalize(glm::vec3(-0.3f, 0.4f, 2.0f));
    p.ke = glm::vec3(0.01f, 0.02f, 0.03f);
    p.shininess = 16;
    Light amb;
    amb.type = LightType::Ambient;
    amb.color = glm::vec3(0.1f);
    std::vector<Light> lights = {amb, pointLight({1, 2, 3}, {1, 0.09f, 0.032f}), spotLight(10, 50, 1),
                                 distantLight({-1, -1, -1}), pointLight({-2, 0.5f, 1})};
    for (SpecularModel m : {SpecularModel::Phong, SpecularModel::BlinnPhong}) {
        auto all = core::shade(lights, m, p);
        EXPECT_EQ(all.total(), all.emission + all.ambient + all.diffuse + all.specular);
        EXPECT_GT(all.diffuse.x, 0.0f);
        EXPECT_GT(all.specular.x, 0.0f);
        core::Components sum;
        SurfacePoint dark = p;
        dark.ke = glm::vec3(0);
        for (const Light& l : lights) {
            auto one = shadeOne(l, m, dark);
            sum.ambient += one.ambient;
            sum.diffuse += one.diffuse;
            sum.specular += one.specular;
        }
        expectVec(all.ambient, sum.ambient, "ambient");
        expectVec(all.diffuse, sum.diffuse, "diffuse");
        expectVec(all.specular, sum.specular, "specular");
        EXPECT_EQ(all.emission, p.ke);
    }
}

TEST(Shading, ShadingModeNames) {
    for (auto m : {core::ShadingMode::Exact, core::ShadingMode::Phong, core::ShadingMode::Gouraud,
                   core::ShadingMode::Flat})
        EXPECT_EQ(core::parseShadingMode(core::toString(m)), m);
    try {
        core::parseShadingMode("smooth");
        FAIL() << "unknown mode accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("smooth"), std::string::npos);
    }
}
