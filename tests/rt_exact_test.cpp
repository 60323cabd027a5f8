// `exact` on analytic spheres against the closed form computed here in double precision:
// ray-ellipsoid intersection and the shading model written again from the spec; the float packet
// model (rt/packet_shade.h) against the same closed form point by point, the packet's mesh hits
// (rt/packet_hits.h) against their interpolation in double, and the packet path against the double
// one-by-one path at scene scales 1 .. 1e-9; the ray caster's camera rays (and a packet's set-up of
// them) against core::cameraRay.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "core/camera.h"
#include "core/shading.h"
#include "core/mesh.h"
#include "rt/embree_scene.h"
#include "rt/packet_hits.h"
#include "rt/packet_shade.h"
#include "rt/ray_tables.h"
#include "rt/render.h"
#include "rt_reference.h"

namespace {

using rtref::DRay;

struct ExactCase {
    std::string name;
    core::LightType light;
    core::SpecularModel model;
};

// `s` with a white 2 x 2 texture on material 0: the same image, but the ray caster shades a textured
// hit one by one where it shades an untextured one 16 at once.
core::Scene withWhiteTexture(core::Scene s) {
    core::Texture white;
    white.name = "white";
    white.width = white.height = 2;
    white.texels.assign(4, glm::vec4(1));
    white.minFilter = white.magFilter = core::Filter::Nearest;
    s.textures.push_back(white);
    s.materials[0].texture = 0;
    return s;
}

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

// Renders `s` in exact mode and checks every counted interior pixel against the closed form to
// 1e-4, over more than `minCounted` pixels; the worst error is recorded in the test's XML.
void expectExactWithin1e4(const core::Scene& s, int minCounted) {
    rt::RenderOptions opt;
    opt.shading = core::ShadingMode::Exact;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    int counted = 0;
    double err = maxError(s, f, counted);
    EXPECT_GT(counted, minCounted);
    EXPECT_LE(err, 1e-4) << "over " << counted << " interior pixels";
    ::testing::Test::RecordProperty("max_abs_error", std::to_string(err));
}

class ExactSphere : public ::testing::TestWithParam<ExactCase> {};

TEST_P(ExactSphere, MatchesClosedFormAwayFromSilhouettes) {
    expectExactWithin1e4(caseScene(GetParam(), glm::mat4(1)), 1200);
}

TEST_P(ExactSphere, EllipsoidThroughWorldFromObject) {
    glm::mat4 m = glm::translate(glm::mat4(1), glm::vec3(0.2f, -0.1f, 0.3f)) *
                  glm::rotate(glm::mat4(1), glm::radians(35.0f), glm::normalize(glm::vec3(1, 2, 0.5f))) *
                  glm::scale(glm::mat4(1), glm::vec3(1.3f, 0.7f, 0.9f));
    expectExactWithin1e4(caseScene(GetParam(), m), 800);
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
    core::Scene s = rtref::nearCutSphereScene();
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

// The packet model against the double closed form at random points, every light type (a spot with
// and without its exponent), both specular models, shininess from 1 to 200 (per lane, through the
// polynomial pow, and whole numbers up to 64, through squaring), and shadow masks that hide lights
// lane by lane.
TEST(PacketShade, MatchesTheDoubleClosedFormLaneByLane) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), colour(0.0f, 1.0f), shin(1.0f, 200.0f);
    std::vector<core::Light> lights = {rtref::ambientLight({0.1f, 0.2f, 0.05f}), rtref::pointLight({2, 3, 4}),
                                       rtref::spotLight({0.5f, 0.5f, 4}, {0, 0, 0}, 20, 40, 2),
                                       rtref::spotLight({-1, 2, 3}, {0, 0, 0}, 25, 25, 0),
                                       rtref::distantLight({-1, -1, -1})};
    int compared = 0, highlights = 0;
    for (core::SpecularModel model : {core::SpecularModel::Phong, core::SpecularModel::BlinnPhong}) {
        for (int round = 0; round < 64; ++round) {
            rt::PacketPoints p;
            std::vector<int32_t> visible(lights.size() * rt::kLanes);
            for (int k = 0; k < rt::kLanes; ++k) {
                const glm::vec3 P(unit(rng), unit(rng), unit(rng));
                p.position.set(k, P);
                p.normal.set(k, glm::normalize(glm::vec3(unit(rng), unit(rng), 0.5f + colour(rng))));
                p.toEye.set(k, glm::normalize(glm::vec3(0, 0, 5) - P));
                for (rt::Lanes3* c : {&p.ka, &p.kd, &p.ks, &p.ke}) c->set(k, {colour(rng), colour(rng), colour(rng)});
                // Odd rounds: whole shininess up to 64 (shaded by squaring), else any.
                p.shininess[k] = round % 2 ? float(1 + (round + 5 * k) % 64) : shin(rng);
                for (size_t i = 0; i < lights.size(); ++i) visible[i * rt::kLanes + size_t(k)] = (round + k + int(i)) % 5 ? -1 : 0;
            }
            for (bool masked : {false, true}) {
                rt::PacketComponents c;
                rt::shadePacket(lights, model, p, masked ? visible.data() : nullptr, c);
                for (int k = 0; k < rt::kLanes; ++k) {
                    std::vector<core::Light> seen;
                    for (size_t i = 0; i < lights.size(); ++i)
                        if (!masked || lights[i].type == core::LightType::Ambient || visible[i * rt::kLanes + size_t(k)])
                            seen.push_back(lights[i]);
                    const rtref::DComponents r = rtref::shadeRef(
                        seen, model, p.position.get(k), p.normal.get(k), p.toEye.get(k), p.ka.get(k), p.kd.get(k),
                        p.ks.get(k), p.ke.get(k), double(p.shininess[k]));
                    const glm::dvec3 got[4] = {c.ambient.get(k), c.diffuse.get(k), c.specular.get(k), c.emission.get(k)};
                    const glm::dvec3 want[4] = {r.ambient, r.diffuse, r.specular, r.emission};
                    for (int j = 0; j < 4; ++j)
                        for (int ch = 0; ch < 3; ++ch) ASSERT_NEAR(got[j][ch], want[j][ch], 1e-4) << "component " << j;
                    highlights += r.specular.x > 1e-3;
                    ++compared;
                }
            }
        }
    }
    EXPECT_EQ(compared, 2 * 64 * 2 * rt::kLanes);
    EXPECT_GT(highlights, compared / 20); // the specular term is exercised, not only its zero
}

// shadePacket's `uniform` material gives every lane what the same material in each lane's arrays
// gives, bit for bit (the whole-packet path hands its one material that way).
TEST(PacketShade, OneUniformMaterialIsThatMaterialInEveryLane) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), colour(0.0f, 1.0f);
    const std::vector<core::Light> lights = {rtref::ambientLight({0.1f, 0.2f, 0.05f}), rtref::pointLight({2, 3, 4}),
                                             rtref::spotLight({0.5f, 0.5f, 4}, {0, 0, 0}, 20, 40, 2),
                                             rtref::distantLight({-1, -1, -1})};
    for (float shininess : {1.0f, 32.0f, 77.5f}) {
        core::Material mat;
        mat.ambient = {colour(rng), colour(rng), colour(rng)};
        mat.diffuse = {colour(rng), colour(rng), colour(rng)};
        mat.specular = {colour(rng), colour(rng), colour(rng)};
        mat.emission = {colour(rng), colour(rng), colour(rng)};
        mat.shininess = shininess;
        rt::PacketPoints p;
        for (int k = 0; k < rt::kLanes; ++k) {
            const glm::vec3 P(unit(rng), unit(rng), unit(rng));
            p.position.set(k, P);
            p.normal.set(k, glm::normalize(glm::vec3(unit(rng), unit(rng), 0.5f + colour(rng))));
            p.toEye.set(k, glm::normalize(glm::vec3(0, 0, 5) - P));
            p.ka.set(k, mat.ambient);
            p.kd.set(k, mat.diffuse);
            p.ks.set(k, mat.specular);
            p.ke.set(k, mat.emission);
            p.shininess[k] = mat.shininess;
        }
        rt::PacketComponents arrays, uniform;
        rt::shadePacket(lights, core::SpecularModel::BlinnPhong, p, nullptr, arrays);
        rt::PacketPoints geometryOnly = p; // the material arrays are not read: poison them
        for (rt::Lanes3* c : {&geometryOnly.ka, &geometryOnly.kd, &geometryOnly.ks, &geometryOnly.ke})
            for (int k = 0; k < rt::kLanes; ++k) c->set(k, glm::vec3(std::nanf("")));
        std::fill(std::begin(geometryOnly.shininess), std::end(geometryOnly.shininess), std::nanf(""));
        rt::shadePacket(lights, core::SpecularModel::BlinnPhong, geometryOnly, nullptr, uniform, &mat);
        EXPECT_EQ(std::memcmp(&arrays, &uniform, sizeof arrays), 0) << "shininess " << shininess;
        float specular = 0;
        for (int k = 0; k < rt::kLanes; ++k) specular += uniform.specular.x[k];
        EXPECT_GT(specular, 0.0f); // the highlight term is in the comparison
    }
}

// How two renders' colours differ: the largest difference of a pixel's r, g or b, and how many
// pixels differ by more than 1e-5.
struct ColourDiff {
    double largest = 0;
    int changed = 0;
};
ColourDiff colourDiff(const core::Frame& a, const core::Frame& b) {
    ColourDiff diff;
    for (size_t i = 0; i < a.color.size(); ++i) {
        double d = 0;
        for (int c = 0; c < 3; ++c) d = std::max(d, double(std::abs(a.color[i][c] - b.color[i][c])));
        diff.changed += d > 1e-5;
        diff.largest = std::max(diff.largest, d);
    }
    return diff;
}

// The float packet path (untextured material) against the double one-by-one path (the same
// material with a white texture: T = 1 exactly) on a sphere of radius r seen from 3r, at every
// scale the scene loader accepts: Embree's barycentrics vanish on triangles this small (an area
// below 1e-18), and the packet must not shade such a hit as if it were at a vertex; nor may a
// shadow ray's offset outgrow the scene. Up to 3e11 (eye at 9e11, inside the loader's 1e12): a
// face's cross product there (~1e20) squares past FLT_MAX, which once lost every face normal
// (shadow acne on the one-by-one path, a NaN shadow-ray origin and Embree's abort on the packet).
TEST(PacketShade, AgreesWithTheDoublePathAtEveryScale) {
    for (float r : {1.0f, 1e-4f, 1e-8f, 1e-9f, 1e6f, 1e10f, 1e11f, 3e11f}) {
        core::Scene plain = rtref::baseScene(19, 11);
        plain.camera.eye = {0, 0, 3 * r};
        plain.camera.near = std::max(1e-9f, 0.1f * r);
        plain.camera.far = std::min(100 * r, 1e12f);
        plain.lights.push_back(rtref::ambientLight({0.1f, 0.1f, 0.1f}));
        plain.lights.push_back(rtref::pointLight({r, r, 3 * r}, {1, 0, 0}));
        plain.objects.push_back(rtref::sphereObject(glm::scale(glm::mat4(1), glm::vec3(r))));
        core::Scene textured = withWhiteTexture(plain);
        for (core::ShadingMode m : {core::ShadingMode::Phong, core::ShadingMode::Flat, core::ShadingMode::Exact}) {
            rt::RenderOptions opt;
            opt.shading = m;
            opt.progress = false;
            const core::Frame packet = rt::render(plain, opt), one = rt::render(textured, opt);
            int covered = 0;
            for (size_t i = 0; i < packet.color.size(); ++i) {
                ASSERT_EQ(packet.color[i].a, one.color[i].a) << "pixel " << i << " at r = " << r;
                covered += packet.color[i].a > 0;
            }
            EXPECT_GT(covered, 60) << "r = " << r;
            EXPECT_LE(colourDiff(packet, one).largest, 1e-4) << "r = " << r << ", mode " << core::toString(m);
            // Nothing stands between the convex sphere's lit side and the light, so shadow rays
            // (their offset relative to the scene, in both paths) change nothing at any scale but
            // at the terminator: a pixel whose smooth normal still sees the light while its face
            // does not is rightly shadowed by the mesh (a change of under 0.03 at 1e6 and 3e11).
            // Acne darkens hundreds of lit pixels by up to their whole value.
            opt.shadows = true;
            const core::Frame packetShadowed = rt::render(plain, opt), oneShadowed = rt::render(textured, opt);
            for (const auto& [shadowed, unshadowed] :
                 {std::pair{&packetShadowed, &packet}, std::pair{&oneShadowed, &one}}) {
                const ColourDiff byShadows = colourDiff(*shadowed, *unshadowed);
                const char* path = shadowed == &packetShadowed ? "packet" : "one-by-one";
                EXPECT_LE(byShadows.changed, 1)
                    << path << " shadow rays at r = " << r << ", mode " << core::toString(m);
                EXPECT_LE(byShadows.largest, 0.03)
                    << path << " shadow rays at r = " << r << ", mode " << core::toString(m);
            }
        }
    }
}

// The same agreement seen from far away through a narrow field of view (a telephoto camera): the
// packet's hit point is the corners' interpolation, whose float rounding is that of the scene's
// coordinates, not of the distance from the eye (a point taken as eye + t dir was off by 2.5e-5 in
// colour at 1e3 and darkened 50 to 170 lit pixels with acne once shadow rays started from it).
TEST(PacketShade, AgreesWithTheDoublePathFromAFarEye) {
    for (float d : {3.0f, 1e2f, 1e3f, 1e4f, 1e5f}) {
        core::Scene plain = rtref::baseScene(41, 31);
        plain.camera.eye = {0.1f, 0.2f, d};
        plain.camera.fovy = glm::degrees(2.0f * std::atan(1.3f / d)); // the unit sphere fills the view
        plain.camera.near = 0.5f * d;
        plain.camera.far = 2 * d;
        plain.lights.push_back(rtref::ambientLight({0.1f, 0.1f, 0.1f}));
        plain.lights.push_back(rtref::pointLight({1, 1, 3}, {1, 0, 0}));
        plain.objects.push_back(rtref::sphereObject(glm::mat4(1)));
        const core::Scene textured = withWhiteTexture(plain);
        for (core::ShadingMode m : {core::ShadingMode::Phong, core::ShadingMode::Flat}) {
            const std::string at = "eye at " + std::to_string(d) + ", " + core::toString(m);
            rt::RenderOptions opt;
            opt.shading = m;
            opt.progress = false;
            const core::Frame packet = rt::render(plain, opt), one = rt::render(textured, opt);
            opt.shadows = true;
            const core::Frame packetShadowed = rt::render(plain, opt), oneShadowed = rt::render(textured, opt);
            int covered = 0;
            for (const glm::vec4& c : packet.color) covered += c.a > 0;
            const int packetChanged = colourDiff(packetShadowed, packet).changed;
            const int oneChanged = colourDiff(oneShadowed, one).changed;
            EXPECT_GT(covered, 400) << at;
            EXPECT_LE(colourDiff(packet, one).largest, 1e-5) << at; // measured: under 5e-6 at every distance
            // Shadow rays change only the terminator's pixels (see above), as many as one by one.
            EXPECT_LE(packetChanged, oneChanged + 1) << at;
            EXPECT_LE(packetChanged, 5) << at;
        }
    }
}

// The packet's pow against std::pow in double over bases 0..1 and exponents 0..225: by squaring
// for whole exponents up to 64, relative error below 6e-8 e; by the polynomial otherwise, below
// 2e-7 (1 + |e log2(base)|), the float rounding of e log2(base) included. A lane's result does not
// depend on the other lanes' exponents.
TEST(PacketShade, PowWithinItsBound) {
    alignas(64) float base[rt::kLanes], exponent[rt::kLanes], out[rt::kLanes], alone[rt::kLanes];
    double worstSquared = 0, worstPolynomial = 0;
    int squared = 0;
    for (int i = 0; i <= 4000; ++i) {
        for (int k = 0; k < rt::kLanes; ++k) {
            base[k] = float(i) / 4000.0f * (1.0f - 0.01f * float(k)) + (k == 15 ? 1e-20f : 0.0f);
            exponent[k] = k == 0 ? 0.0f : float(k * k) + 0.37f * float(i % 7);
        }
        rt::powPacket(base, exponent, out);
        for (int k = 0; k < rt::kLanes; ++k) {
            const double want = std::pow(double(base[k]), double(exponent[k]));
            if (base[k] == 0.0f && exponent[k] > 0) {
                ASSERT_EQ(out[k], 0.0f);
                continue;
            }
            const double e = exponent[k], y = std::abs(e * std::log2(double(base[k])));
            const double relative = std::abs(double(out[k]) / want - 1.0);
            if (e == 0) {
                ASSERT_EQ(out[k], 1.0f);
            } else if (y > 64) { // below 2^-64
                continue;
            } else if (e == std::floor(e) && e <= 64) {
                worstSquared = std::max(worstSquared, relative / e);
                ++squared;
            } else {
                worstPolynomial = std::max(worstPolynomial, relative / (1.0 + y));
            }
        }
        // Lane 3 (exponent 9 or 9.37..) alone among exponents that are all whole, or all not.
        for (float other : {2.0f, 2.5f}) {
            float e[rt::kLanes];
            std::fill(e, e + rt::kLanes, other);
            e[3] = exponent[3];
            rt::powPacket(base, e, alone);
            ASSERT_EQ(alone[3], out[3]) << "lane 3 depends on the others' exponents, i = " << i;
        }
    }
    EXPECT_LE(worstSquared, 6e-8);
    EXPECT_LE(worstPolynomial, 2e-7);
    EXPECT_GT(squared, 1000); // both forms are exercised
}

// PixelCamera is core::cameraRay bit for bit; RayTables (float column and row terms) is within
// 1e-6 of it in each direction component and relatively in tNear and tFar, at every pixel of odd
// and even sizes and at the strata's sub-pixel offsets.
TEST(PrimaryRays, PixelCameraIsCameraRayAndTablesAreWithinTheirBound) {
    core::Camera cams[2];
    cams[0].eye = {0, 0, 2.8f};
    cams[0].target = {0, 0, 0};
    cams[0].up = {0, 1, 0};
    cams[0].fovy = 45;
    cams[1].eye = {3.1f, -2.2f, 7.5f};
    cams[1].target = {0.3f, 0.4f, -1};
    cams[1].up = {0.2f, 1, 0.1f};
    cams[1].fovy = 70;
    cams[1].near = 0.01f;
    cams[1].far = 1000;
    double worstDir = 0, worstT = 0;
    for (const core::Camera& cam : cams) {
        for (glm::ivec2 size : {glm::ivec2(37, 23), glm::ivec2(64, 48)}) {
            const rt::PixelCamera pc(cam, size.x, size.y);
            for (int strata : {1, 2, 3}) {
                const rt::RayTables tables(pc, strata);
                for (int sj = 0; sj <= strata; ++sj)
                    for (int si = 0; si <= strata; ++si)
                        for (int y = 0; y < size.y; ++y)
                            for (int x = 0; x < size.x; ++x) {
                                const glm::vec2 px(float(x) + rt::RayTables::offset(si, strata),
                                                   float(y) + rt::RayTables::offset(sj, strata));
                                const core::Ray want = core::cameraRay(cam, size.x, size.y, px);
                                const core::Ray exact = pc.ray(px.x, px.y);
                                ASSERT_EQ(exact.dir, want.dir);
                                ASSERT_EQ(exact.tNear, want.tNear);
                                ASSERT_EQ(exact.tFar, want.tFar);
                                const core::Ray got = tables.ray(x, y, si, sj);
                                ASSERT_EQ(got.origin, want.origin);
                                for (int c = 0; c < 3; ++c)
                                    worstDir = std::max(worstDir, double(std::abs(got.dir[c] - want.dir[c])));
                                worstT = std::max(worstT, std::abs(double(got.tNear) / double(want.tNear) - 1.0));
                                worstT = std::max(worstT, std::abs(double(got.tFar) / double(want.tFar) - 1.0));
                            }
            }
        }
    }
    EXPECT_LE(worstDir, 1e-6);
    EXPECT_LE(worstT, 1e-6);
    EXPECT_GT(worstDir, 0.0); // float terms are not the double path (else this bound says nothing)
}

// The packet's ray set-up is RayTables::ray bit for bit in every lane, with the fields
// rtcIntersect16 needs before a trace, and masks the lanes outside the image.
TEST(PrimaryRays, PacketRaysAreTheTablesRaysBitForBit) {
    core::Camera cam;
    cam.eye = {3.1f, -2.2f, 7.5f};
    cam.target = {0.3f, 0.4f, -1};
    cam.up = {0.2f, 1, 0.1f};
    cam.fovy = 70;
    const int w = 37, h = 23; // blocks cut by both edges
    const rt::PixelCamera pc(cam, w, h);
    const rt::RayTables tables(pc, 2);
    int blocks = 0;
    for (int s = 0; s <= 2; ++s)
        for (int by = 0; by < h; by += 4)
            for (int bx = 0; bx < w; bx += 4) {
                alignas(64) RTCRayHit16 rh;
                alignas(64) int32_t valid[rt::kLanes];
                const int n = rt::packetRays(tables, bx, by, s, s, rh, valid);
                ASSERT_EQ(n, std::min(4, w - bx) * std::min(4, h - by));
                for (int k = 0; k < rt::kLanes; ++k) {
                    const int x = bx + k % 4, y = by + k / 4;
                    ASSERT_EQ(valid[k], x < w && y < h ? -1 : 0) << "lane " << k;
                    const core::Ray want = tables.ray(x, y, s, s); // the tables run 3 past the image
                    ASSERT_EQ(rh.ray.dir_x[k], want.dir.x);
                    ASSERT_EQ(rh.ray.dir_y[k], want.dir.y);
                    ASSERT_EQ(rh.ray.dir_z[k], want.dir.z);
                    ASSERT_EQ(rh.ray.tnear[k], want.tNear);
                    ASSERT_EQ(rh.ray.tfar[k], want.tFar);
                    ASSERT_EQ(glm::vec3(rh.ray.org_x[k], rh.ray.org_y[k], rh.ray.org_z[k]), want.origin);
                    ASSERT_EQ(rh.ray.time[k], 0.0f);
                    ASSERT_EQ(rh.ray.mask[k], ~0u);
                    ASSERT_EQ(rh.ray.id[k], unsigned(k));
                    ASSERT_EQ(rh.ray.flags[k], 0u);
                    ASSERT_EQ(rh.hit.geomID[k], RTC_INVALID_GEOMETRY_ID);
                    ASSERT_EQ(rh.hit.instID[0][k], RTC_INVALID_GEOMETRY_ID);
                }
                ++blocks;
            }
    EXPECT_EQ(blocks, 3 * 6 * 10);
}

// rt::hitLanes and rt::wholePacketHits against their definitions lane by lane, at every width:
// random packets of missed, invalid and hit lanes on one geometry or two, with barycentrics (0, 0)
// at some hits and at some misses (which must not count).
TEST(PacketHits, HitLanesAndWholePacketHitsAreTheirDefinitions) {
    std::mt19937 rng(5);
    const int widest = rt::packetWidth();
    int oneGeometry = 0, twoGeometries = 0, none = 0, atP0 = 0;
    for (int round = 0; round < 400; ++round) {
        alignas(64) RTCHit16 h;
        alignas(64) int32_t valid[rt::kLanes];
        const unsigned second = round % 3 ? 2u : 7u; // the geometry some packets also meet
        for (int k = 0; k < rt::kLanes; ++k) {
            valid[k] = rng() % 8 ? -1 : 0;
            const unsigned r = unsigned(rng() % 10);
            h.geomID[k] = r < 3 ? RTC_INVALID_GEOMETRY_ID : (round % 4 == 0 && r == 9) ? second : 5u;
            h.primID[k] = unsigned(rng() % 1000);
            const bool zero = rng() % 12 == 0;
            h.u[k] = zero ? 0.0f : float(rng() % 100) / 100.0f;
            h.v[k] = zero ? 0.0f : float(rng() % 100) / 100.0f;
        }
        if (round % 50 == 0) std::fill(h.geomID, h.geomID + rt::kLanes, RTC_INVALID_GEOMETRY_ID);
        int hits = 0;
        std::set<unsigned> met;
        bool hitAtP0 = false;
        for (int k = 0; k < rt::kLanes; ++k)
            if (valid[k] && h.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
                ++hits;
                met.insert(h.geomID[k]);
                hitAtP0 = hitAtP0 || (h.u[k] == 0.0f && h.v[k] == 0.0f);
            }
        for (int width = 4; width <= widest; width *= 2) {
            rt::limitPacketWidth(width);
            alignas(64) int32_t hit[rt::kLanes];
            unsigned geometry = 12345;
            ASSERT_EQ(rt::hitLanes(valid, h, hit, geometry), hits) << "round " << round << ", width " << width;
            EXPECT_EQ(geometry, met.size() == 1 ? *met.begin() : RTC_INVALID_GEOMETRY_ID) << "round " << round;
            alignas(64) uint32_t prim[rt::kLanes];
            alignas(64) float b1[rt::kLanes], b2[rt::kLanes];
            EXPECT_EQ(rt::wholePacketHits(hit, h, prim, b1, b2), hitAtP0) << "round " << round;
            for (int k = 0; k < rt::kLanes; ++k) {
                const bool in = valid[k] && h.geomID[k] != RTC_INVALID_GEOMETRY_ID;
                ASSERT_EQ(hit[k], in ? -1 : 0) << "lane " << k;
                EXPECT_EQ(prim[k], in ? h.primID[k] : 0u);
                EXPECT_EQ(b1[k], in ? h.u[k] : 0.0f);
                EXPECT_EQ(b2[k], in ? h.v[k] : 0.0f);
            }
        }
        rt::limitPacketWidth(0);
        oneGeometry += met.size() == 1;
        twoGeometries += met.size() == 2;
        none += met.empty();
        atP0 += hitAtP0;
    }
    EXPECT_GT(oneGeometry, 50); // every case is exercised
    EXPECT_GT(twoGeometries, 50);
    EXPECT_GE(none, 8);
    EXPECT_GT(atP0, 50);
}

// rt::meshSurface against the interpolation written here in double, lane by lane, on random
// triangles of a random mesh: P, the unit interpolated normal (and the face normal when flat or
// without vertex normals), V, the view depth and uv; the two-sided flip; the lanes not asked for
// keep what they held; a mesh without face normals gets them in double.
TEST(PacketHits, MeshSurfaceIsTheInterpolationAtEveryLaneAskedFor) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f), bary(0.0f, 1.0f);
    core::Mesh m;
    for (int i = 0; i < 40; ++i) {
        m.positions.push_back({unit(rng), unit(rng), unit(rng)});
        m.normals.push_back(glm::normalize(glm::vec3(unit(rng), unit(rng), 1.5f)));
        m.uvs.push_back({bary(rng), bary(rng)});
    }
    for (uint32_t i = 0; i < 30; ++i) m.triangles.push_back({i, i + 3, i + 7});
    core::computeFaceNormals(m);
    int checked = 0, flipped = 0;
    for (int variant = 0; variant < 8; ++variant) {
        rt::MeshHitSettings s;
        s.eye = {0.3f, -0.2f, 4};
        s.forward = glm::normalize(glm::vec3(-0.1f, 0.05f, -1));
        s.smooth = variant & 1;
        s.twoSided = variant & 2;
        s.uv = true;
        core::Mesh mesh = m;
        if (variant & 4) mesh.faceNormals.clear();
        rt::PacketSurface out;
        const float sentinel = 123.0f;
        for (float* f : {out.position.x, out.normal.x, out.toEye.x, out.faceNormal.x})
            std::fill(f, f + 3 * rt::kLanes, sentinel);
        for (float* f : {out.depth, out.u, out.v}) std::fill(f, f + rt::kLanes, sentinel);
        alignas(64) int32_t lanes[rt::kLanes];
        alignas(64) uint32_t prim[rt::kLanes];
        alignas(64) float b1[rt::kLanes], b2[rt::kLanes];
        for (int k = 0; k < rt::kLanes; ++k) {
            lanes[k] = (k + variant) % 3 ? -1 : 0;
            prim[k] = uint32_t(rng() % 30);
            b1[k] = 0.5f * bary(rng);
            b2[k] = 0.5f * bary(rng);
        }
        rt::meshSurface(mesh, s, lanes, prim, b1, b2, out);
        for (int k = 0; k < rt::kLanes; ++k) {
            if (!lanes[k]) {
                EXPECT_EQ(out.position.get(k), glm::vec3(sentinel)) << "lane " << k << " not asked for";
                EXPECT_EQ(out.depth[k], sentinel);
                EXPECT_EQ(out.u[k], sentinel);
                continue;
            }
            const glm::uvec3 t = m.triangles[prim[k]];
            const double c1 = b1[k], c2 = b2[k], c0 = 1.0 - c1 - c2;
            auto at = [&](const auto& a) { return c0 * glm::dvec3(a[t.x]) + c1 * glm::dvec3(a[t.y]) + c2 * glm::dvec3(a[t.z]); };
            const glm::dvec3 P = at(m.positions);
            const glm::dvec3 ng = glm::normalize(glm::cross(glm::dvec3(m.positions[t.y]) - glm::dvec3(m.positions[t.x]),
                                                            glm::dvec3(m.positions[t.z]) - glm::dvec3(m.positions[t.x])));
            const glm::dvec3 V = glm::normalize(glm::dvec3(s.eye) - P);
            glm::dvec3 N = s.smooth ? glm::normalize(at(m.normals)) : ng;
            if (s.twoSided && glm::dot(ng, V) < 0) {
                N = -N;
                ++flipped;
            }
            const glm::dvec2 uv = c0 * glm::dvec2(m.uvs[t.x]) + c1 * glm::dvec2(m.uvs[t.y]) + c2 * glm::dvec2(m.uvs[t.z]);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(out.position.get(k)[c], P[c], 1e-6) << "lane " << k;
                EXPECT_NEAR(out.faceNormal.get(k)[c], ng[c], 1e-6);
                EXPECT_NEAR(out.normal.get(k)[c], N[c], 1e-6);
                EXPECT_NEAR(out.toEye.get(k)[c], V[c], 1e-6);
            }
            EXPECT_NEAR(out.depth[k], glm::dot(P - glm::dvec3(s.eye), glm::dvec3(s.forward)), 1e-5);
            EXPECT_NEAR(out.u[k], uv.x, 1e-6);
            EXPECT_NEAR(out.v[k], uv.y, 1e-6);
            ++checked;
        }
    }
    EXPECT_GT(checked, 60);
    EXPECT_GT(flipped, 0); // the flip is exercised
}

// Every layer of `a` and `b` the same, bit for bit (`at`: which render, for the message).
void expectSameFrame(const core::Frame& a, const core::Frame& b, const std::string& at) {
    auto same = [&](const auto& x, const auto& y, const char* layer) {
        ASSERT_EQ(x.size(), y.size()) << layer;
        EXPECT_EQ(std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])), 0) << layer << ", " << at;
    };
    same(a.color, b.color, "color");
    same(a.normal, b.normal, "normal");
    same(a.depth, b.depth, "depth");
    same(a.object, b.object, "object");
    same(a.uv, b.uv, "uv");
    same(a.ambient, b.ambient, "ambient");
    same(a.diffuse, b.diffuse, "diffuse");
    same(a.specular, b.specular, "specular");
    same(a.emission, b.emission, "emission");
}

// The packet whose hits are all on one mesh with one material (tracePacket's whole-packet path)
// gives what the general packet path gives, bit for bit: the same sphere with every other triangle
// on a copy of the material (the same values under another index) takes the general path. Every
// layer, phong and flat, with and without shadow rays, one and four samples per pixel.
TEST(PacketHits, OneMaterialPacketIsTheGeneralPathBitForBit) {
    core::Scene one = rtref::baseScene(42, 30); // edge blocks with lanes outside the image
    one.camera.eye = {0.4f, 0.3f, 2.6f};
    one.lights.push_back(rtref::ambientLight({0.1f, 0.1f, 0.1f}));
    one.lights.push_back(rtref::pointLight({2, 3, 3}));
    one.objects.push_back(rtref::sphereObject(glm::mat4(1), 48, 24));
    core::Scene mixed = one;
    mixed.materials.push_back(mixed.materials[0]);
    core::Mesh& mesh = mixed.objects[0].mesh;
    mesh.materials.resize(mesh.triangles.size());
    for (size_t t = 0; t < mesh.triangles.size(); ++t) mesh.materials[t] = uint32_t(t % 2);
    for (core::ShadingMode mode : {core::ShadingMode::Phong, core::ShadingMode::Flat})
        for (bool shadows : {false, true})
            for (int spp : {1, 4}) {
                rt::RenderOptions opt;
                opt.shading = mode;
                opt.shadows = shadows;
                opt.spp = spp;
                opt.progress = false;
                rt::RenderStats a, b;
                const core::Frame whole = rt::render(one, opt, &a), general = rt::render(mixed, opt, &b);
                const std::string at = std::string(core::toString(mode)) + (shadows ? " shadows" : "") + " spp " +
                                       std::to_string(spp);
                expectSameFrame(whole, general, at);
                EXPECT_EQ(a.shadowRays, b.shadowRays) << at;
                int covered = 0;
                for (const glm::vec4& c : whole.color) covered += c.a > 0;
                EXPECT_GT(covered, 200) << at;
                EXPECT_LT(covered, 42 * 30) << at; // background too
            }
}

// EmbreeScene marks a mesh as having one material (what lets a packet on it skip each lane's
// material) only when materialIndex gives every triangle the same one: all the same, or no
// per-triangle materials; not one different triangle, nor a list that misses triangles.
TEST(PacketHits, OneMaterialMeshesAreTheOnesWithOneMaterialIndex) {
    core::Scene s = rtref::baseScene(8, 8);
    s.materials.push_back(s.materials[0]);
    const core::Object sphere = rtref::sphereObject(glm::mat4(1), 16, 8);
    const size_t n = sphere.mesh.triangles.size();
    auto withMaterials = [&](std::vector<uint32_t> materials) {
        core::Object o = sphere;
        o.mesh.materials = std::move(materials);
        return o;
    };
    std::vector<uint32_t> oneDifferent(n, 1);
    oneDifferent[n / 2] = 0;
    s.objects = {withMaterials(std::vector<uint32_t>(n, 1)), withMaterials({}), withMaterials(oneDifferent),
                 withMaterials(std::vector<uint32_t>(n - 1, 1))};
    const rt::EmbreeScene embree(s, false);
    EXPECT_TRUE(embree.geometry(0).oneMaterial);
    EXPECT_TRUE(embree.geometry(1).oneMaterial);
    EXPECT_FALSE(embree.geometry(2).oneMaterial);
    EXPECT_FALSE(embree.geometry(3).oneMaterial);
}

// Two mesh spheres (packets that meet both) in a 42 x 30 image (blocks at its edge, with lanes
// outside it), lit by `lights`.
core::Scene twoSpheresAtTheEdges(const std::vector<core::Light>& lights) {
    core::Scene s = rtref::baseScene(42, 30);
    s.camera.eye = {0.4f, 0.3f, 2.6f};
    s.lights = lights;
    s.objects.push_back(rtref::sphereObject(glm::mat4(1), 48, 24));
    s.objects.push_back(rtref::sphereObject(glm::translate(glm::mat4(1), {0.9f, 0.6f, 0.6f}) *
                                            glm::scale(glm::mat4(1), glm::vec3(0.3f))));
    return s;
}

// The packet kernels at every vector width this CPU has (8 lanes at once with AVX2, 4 with SSE2;
// rt::limitPacketWidth picks the narrower one) give the same frame bit for bit,
// every layer: phong, flat and exact (analytic spheres), with and without shadow rays, one sample
// and four, blocks at the image's edge with lanes outside it, and packets that meet two objects.
TEST(PacketWidths, EveryWidthRendersTheSameFrameBitForBit) {
    const core::Scene s = twoSpheresAtTheEdges({rtref::ambientLight({0.1f, 0.1f, 0.1f}), rtref::pointLight({2, 3, 3}),
                                                rtref::spotLight({0.5f, 0.5f, 4}, {0, 0, 0}, 20, 40, 2),
                                                rtref::distantLight({-1, -1, -1})});
    const int widest = rt::packetWidth();
    ASSERT_TRUE(widest == 4 || widest == 8) << widest;
    int compared = 0;
    for (core::ShadingMode mode : {core::ShadingMode::Phong, core::ShadingMode::Flat, core::ShadingMode::Exact})
        for (bool shadows : {false, true})
            for (int spp : {1, 4}) {
                rt::RenderOptions opt;
                opt.shading = mode;
                opt.shadows = shadows;
                opt.spp = spp;
                opt.progress = false;
                rt::limitPacketWidth(4);
                ASSERT_EQ(rt::packetWidth(), 4);
                const core::Frame narrow = rt::render(s, opt);
                for (int width = 8; width <= widest; width *= 2) {
                    rt::limitPacketWidth(width);
                    ASSERT_EQ(rt::packetWidth(), width);
                    const core::Frame wide = rt::render(s, opt);
                    const std::string at = std::string(core::toString(mode)) + (shadows ? " shadows" : "") + " spp " +
                                           std::to_string(spp) + ", " + std::to_string(width) + " lanes against 4";
                    expectSameFrame(narrow, wide, at);
                    ++compared;
                }
            }
    rt::limitPacketWidth(0);
    EXPECT_EQ(rt::packetWidth(), widest);
    EXPECT_EQ(compared, widest == 8 ? 12 : 0); // a CPU without AVX2 has one width only
}

// Shadow packets through each of Embree's builds up to the CPU's (SSE4.2, AVX2, AVX-512): its AVX2
// build reads the lanes a packet's mask leaves out, and once aborted on what they held (a NaN
// direction, a negative tnear) on every AVX2 CPU. Each build's frame is the default build's, up to
// the traversal's own rounding at a few silhouette pixels.
TEST(PacketWidths, ShadowPacketsOnEveryEmbreeBuild) {
    const core::Scene s = twoSpheresAtTheEdges({rtref::pointLight({2, 3, 3}), rtref::distantLight({-1, -1, -1})});
    rt::RenderOptions opt;
    opt.shading = core::ShadingMode::Phong;
    opt.shadows = true;
    opt.progress = false;
    rt::RenderStats base;
    const core::Frame want = rt::render(s, opt, &base);
    EXPECT_GT(base.shadowRays, 0u);
    for (const char* isa : {"sse4.2", "avx2", "avx512"}) {
        opt.embreeMaxIsa = isa;
        rt::RenderStats stats;
        const core::Frame got = rt::render(s, opt, &stats);
        ASSERT_EQ(got.color.size(), want.color.size());
        size_t differ = 0;
        for (size_t i = 0; i < got.color.size(); ++i)
            differ += glm::any(glm::greaterThan(glm::abs(got.color[i] - want.color[i]), glm::vec4(1e-4f)));
        EXPECT_LE(differ, got.color.size() / 100) << isa;
        EXPECT_NEAR(double(stats.shadowRays), double(base.shadowRays), 0.01 * double(base.shadowRays)) << isa;
    }
}

} // namespace

namespace {

// Light `type` from (-3, 3, 0), or travelling that way, towards (1.5, 0, 0): past a sphere at
// (0, 1, 0), so that its shadow falls on the plane y = 0 at (1.5, 0, 0), beside the sphere as the
// camera above sees it. The switch has no default: a type added to the enum must be placed here.
core::Light lightOfType(core::LightType type) {
    core::Light l;
    l.type = type;
    l.diffuse = l.specular = glm::vec3(0.8f);
    switch (type) {
    case core::LightType::Ambient: l.color = glm::vec3(0.2f); break;
    case core::LightType::Point: l.position = {-3, 3, 0}; break;
    case core::LightType::Spot:
        l.position = {-3, 3, 0};
        l.direction = glm::vec3(4.5f, -3, 0);
        l.innerAngle = 30;
        l.outerAngle = 40;
        break;
    case core::LightType::Distant: l.direction = glm::vec3(4.5f, -3, 0); break;
    }
    core::finalizeLight(l);
    return l;
}

} // namespace

// `--shadows` over every type of core::kLightTypeNames, in both shading paths (an untextured scene
// shades 16 hits at once, a textured one one by one): a point of the plane that the type's light
// reaches without shadows and the sphere hides from it with them is darker (its diffuse at most a
// tenth), and no point is brighter. An ambient light has no direction (the model): it casts no
// shadow, and shadow rays change nothing.
TEST(RtShadows, EveryLightTypeWithADirectionCastsTheSphereShadow) {
    for (const auto& [type, name] : core::kLightTypeNames) {
        core::Scene plain = rtref::baseScene(32, 24);
        plain.camera.eye = {0, 6, 0};
        plain.camera.up = {0, 0, -1};
        plain.objects.push_back(rtref::sphereObject(glm::translate(glm::mat4(1), glm::vec3(0, 1, 0)) *
                                                    glm::scale(glm::mat4(1), glm::vec3(0.5f))));
        core::Object plane;
        plane.shape = core::Shape::Plane;
        plane.mesh = core::makePlane({8, 8}, {1, 1});
        plane.mesh.materials.assign(plane.mesh.triangleCount(), 0);
        plain.objects.push_back(plane);
        plain.lights = {lightOfType(type)};
        core::Scene textured = withWhiteTexture(plain);
        for (const core::Scene* s : {&plain, &textured}) {
            rt::RenderOptions opt;
            opt.progress = false;
            const core::Frame lit = rt::render(*s, opt);
            opt.shadows = true;
            const core::Frame shadowed = rt::render(*s, opt);
            const char* path = s == &plain ? "packets" : "one by one";
            int darkened = 0;
            for (size_t i = 0; i < lit.pixelCount(); ++i) {
                EXPECT_LE(shadowed.color[i].r, lit.color[i].r) << name << ", " << path << ", pixel " << i;
                darkened += lit.diffuse[i].r > 0.05f && shadowed.diffuse[i].r <= 0.1f * lit.diffuse[i].r;
            }
            if (type == core::LightType::Ambient) {
                EXPECT_EQ(darkened, 0) << path;
                EXPECT_EQ(shadowed.color, lit.color) << path;
            } else {
                EXPECT_GT(darkened, 20) << name << ", " << path; // the shadow: dozens of pixels at 32 x 24
            }
        }
    }
}
