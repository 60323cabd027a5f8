// `exact` on the analytic torus and cylinder against closed forms and oracles written here in
// double precision: the hit point (view depth), normal, uv and colour at chosen pixels; rays that
// graze the surface or pass through the torus's hole; the (s, t) parameterization shared with the
// tessellations; and the mesh `phong` image converging to `exact` as the tessellation is refined.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "core/shapes.h"
#include "rt/analytic.h"
#include "rt/embree_scene.h"
#include "rt/packet_shade.h"
#include "rt/render.h"
#include "rt_reference.h"

namespace {

using rtref::DRay;

constexpr double kTwoPi = 2 * M_PI;

double wrapTurns(double a) { // angle -> [0, 1) turns
    double s = a / kTwoPi;
    return s < 0 ? s + 1 : s;
}

// ---- oracles, object space --------------------------------------------------------------------

// The exact distance to the torus (R, r) around +Y: |(|p_xz| - R, y)| - r.
double torusDistance(double R, double r, const glm::dvec3& p) {
    double q = std::sqrt(p.x * p.x + p.z * p.z) - R;
    return std::sqrt(q * q + p.y * p.y) - r;
}

// Sphere tracing with that exact distance (it never steps over the surface): the first t where
// the object-space ray o + t d comes within 1e-13 of the torus; nullopt on a miss, or when it
// takes too many steps (a grazing ray: undecided).
std::optional<double> traceTorus(double R, double r, glm::dvec3 o, glm::dvec3 d, double tNear, double tFar,
                                 bool* undecided = nullptr) {
    double len = glm::length(d);
    glm::dvec3 u = d / len;
    double s = tNear * len;
    if (undecided) *undecided = false;
    for (int i = 0; i < 20000; ++i) {
        double dist = torusDistance(R, r, o + s * u);
        if (dist < 1e-13) return s / len;
        s += dist;
        if (s > tFar * len) return std::nullopt;
    }
    if (undecided) *undecided = true;
    return std::nullopt;
}

struct CylinderOracleHit {
    double t;
    int part; // 0 side, 1 top, 2 bottom
};

// The textbook quadratic and the two cap planes, in double.
std::optional<CylinderOracleHit> hitCylinder(double radius, double h, bool caps, glm::dvec3 o, glm::dvec3 d,
                                             double tNear, double tFar) {
    std::optional<CylinderOracleHit> best;
    auto take = [&](double t, int part) {
        if (t >= tNear && t <= tFar && (!best || t < best->t)) best = CylinderOracleHit{t, part};
    };
    double a = d.x * d.x + d.z * d.z, b = 2 * (o.x * d.x + o.z * d.z), c = o.x * o.x + o.z * o.z - radius * radius;
    double disc = b * b - 4 * a * c;
    if (a > 0 && disc >= 0)
        for (double sgn : {-1.0, 1.0}) {
            double t = (-b + sgn * std::sqrt(disc)) / (2 * a);
            if (std::abs(o.y + t * d.y) <= h) take(t, 0);
        }
    if (caps && d.y != 0)
        for (int side : {1, -1}) {
            double t = (side * h - o.y) / d.y;
            glm::dvec3 p = o + t * d;
            if (p.x * p.x + p.z * p.z <= radius * radius) take(t, side > 0 ? 1 : 2);
        }
    return best;
}

// ---- scenes -------------------------------------------------------------------------------------

glm::mat4 torusTransform() {
    return glm::translate(glm::mat4(1), glm::vec3(0.1f, -0.05f, 0.2f)) *
           glm::rotate(glm::mat4(1), glm::radians(55.0f), glm::normalize(glm::vec3(1, 0.2f, 0))) *
           glm::scale(glm::mat4(1), glm::vec3(1.25f, 0.8f, 0.95f));
}

glm::mat4 cylinderTransform() {
    return glm::translate(glm::mat4(1), glm::vec3(-0.1f, 0.05f, 0)) *
           glm::rotate(glm::mat4(1), glm::radians(40.0f), glm::normalize(glm::vec3(1, 0, 0.4f))) *
           glm::scale(glm::mat4(1), glm::vec3(0.9f, 1.2f, 0.7f));
}

core::Object torusObject(const glm::mat4& m, int segments, int rings, float R = 1.0f, float r = 0.4f) {
    core::Object obj;
    obj.shape = core::Shape::Torus;
    obj.torus = core::AnalyticTorus{R, r, m};
    obj.mesh = core::makeTorus(R, r, segments, rings);
    core::transformMesh(obj.mesh, m);
    obj.mesh.materials.assign(obj.mesh.triangleCount(), 0);
    obj.material = 0;
    return obj;
}

core::Object cylinderObject(const glm::mat4& m, int segments, int rings, bool caps, float radius = 0.8f,
                            float height = 1.6f) {
    core::Object obj;
    obj.shape = core::Shape::Cylinder;
    obj.cylinder = core::AnalyticCylinder{radius, height, caps, m};
    obj.mesh = core::makeCylinder(radius, height, segments, rings, caps);
    core::transformMesh(obj.mesh, m);
    obj.mesh.materials.assign(obj.mesh.triangleCount(), 0);
    obj.material = 0;
    return obj;
}

core::Scene litScene(int w, int h) {
    core::Scene s = rtref::baseScene(w, h);
    s.lights.push_back(rtref::ambientLight({0.2f, 0.15f, 0.1f}));
    s.lights.push_back(rtref::pointLight({2, 3, 4}));
    s.lights.push_back(rtref::distantLight({-1, -0.5f, -1}));
    return s;
}

core::Frame renderMode(const core::Scene& s, core::ShadingMode mode) {
    rt::RenderOptions opt;
    opt.shading = mode;
    opt.progress = false;
    return rt::render(s, opt);
}

// What the test expects at one pixel, from the oracle.
struct Expected {
    glm::dvec3 P, N; // world; N outward (before the two-sided flip)
    glm::dvec2 uv;
};

struct Tally {
    int pixels = 0;
    double depth = 0, normal = 0, uv = 0, colour = 0; // worst absolute errors
};

// Compares every pixel of `f` for which `expect` gives a value (those it has chosen).
template <class F>
Tally checkPixels(const core::Scene& s, const core::Frame& f, F expect) {
    Tally t;
    const core::Material& m = s.materials[0];
    glm::dvec3 eye(s.camera.eye), fwd = glm::normalize(glm::dvec3(s.camera.target) - eye);
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            DRay r = rtref::cameraRay(s.camera, s.width, s.height, x + 0.5, y + 0.5);
            std::optional<Expected> e = expect(x, y, r);
            if (!e) continue;
            size_t i = size_t(y) * size_t(s.width) + size_t(x);
            EXPECT_EQ(f.object[i], 1u) << "(" << x << ", " << y << ")";
            glm::dvec3 V = glm::normalize(r.o - e->P);
            glm::dvec3 N = glm::dot(e->N, V) < 0 ? -e->N : e->N;
            glm::dvec3 c = rtref::shadeRef(s, m, e->P, N, V).total();
            t.depth = std::max(t.depth, std::abs(double(f.depth[i]) - glm::dot(e->P - eye, fwd)));
            t.normal = std::max(t.normal, glm::length(glm::dvec3(f.normal[i]) - N));
            t.uv = std::max(t.uv, glm::length(glm::dvec2(f.uv[i]) - e->uv));
            for (int k = 0; k < 3; ++k) t.colour = std::max(t.colour, std::abs(double(f.color[i][k]) - c[k]));
            ++t.pixels;
        }
    return t;
}

// A periodic coordinate this close to its seam may wrap either way: such pixels are not chosen.
bool nearSeam(double u) { return u < 1e-3 || u > 1 - 1e-3; }

TEST(AnalyticTorus, MatchesClosedFormThroughNonUniformTransform) {
    core::Scene s = litScene(96, 72);
    glm::mat4 m = torusTransform();
    s.objects.push_back(torusObject(m, 24, 12)); // a coarse mesh: exact must not use it
    core::Frame f = renderMode(s, core::ShadingMode::Exact);
    const double R = 1.0, r = 0.4;
    glm::dmat4 inv = glm::inverse(glm::dmat4(m));
    glm::dmat3 nrm = glm::transpose(glm::inverse(glm::dmat3(glm::dmat4(m))));
    int grazing = 0;
    Tally t = checkPixels(s, f, [&](int, int, const DRay& ray) -> std::optional<Expected> {
        glm::dvec3 o = glm::dvec3(inv * glm::dvec4(ray.o, 1)), d = glm::dvec3(inv * glm::dvec4(ray.d, 0));
        auto hit = traceTorus(R, r, o, d, ray.tNear, ray.tFar);
        if (!hit) return std::nullopt;
        glm::dvec3 p = o + *hit * d;
        double rho = std::sqrt(p.x * p.x + p.z * p.z);
        glm::dvec3 nObj = glm::normalize(p - glm::dvec3(p.x, 0, p.z) * (R / rho));
        glm::dvec3 N = glm::normalize(nrm * nObj);
        if (std::abs(glm::dot(N, ray.d)) < 0.25) { // grazing: the silhouette, left out
            ++grazing;
            return std::nullopt;
        }
        glm::dvec2 uv(wrapTurns(std::atan2(-p.z, p.x)), wrapTurns(std::atan2(p.y, rho - R)));
        if (nearSeam(uv.x) || nearSeam(uv.y)) return std::nullopt;
        return Expected{ray.o + *hit * ray.d, N, uv};
    });
    EXPECT_GT(t.pixels, 800);
    EXPECT_GT(grazing, 20);
    EXPECT_LE(t.depth, 1e-5);
    EXPECT_LE(t.normal, 1e-5);
    EXPECT_LE(t.uv, 1e-5);
    EXPECT_LE(t.colour, 1e-5);
    RecordProperty("colour_error", std::to_string(t.colour));
}

// The torus and the cylinder 1e5 from the world origin (camera and lights moved with them): the
// depth layer keeps the double point (a float point would stair-step it by ~1e-3 there). Colour is
// not held: the shading model takes float positions, which are only 2^-24 of 1e5 precise.
TEST(AnalyticShapes, DepthAndNormalHoldFarFromTheOrigin) {
    const glm::vec3 offset(1e5f, -1e5f, 1e5f);
    for (int shape = 0; shape < 2; ++shape) {
        core::Scene s = litScene(64, 48);
        s.camera.eye += offset;
        s.camera.target += offset;
        for (core::Light& l : s.lights) l.position += offset;
        const glm::mat4 m = glm::translate(glm::mat4(1), offset) * (shape == 0 ? torusTransform() : cylinderTransform());
        s.objects.push_back(shape == 0 ? torusObject(m, 24, 12) : cylinderObject(m, 12, 2, true));
        core::Frame f = renderMode(s, core::ShadingMode::Exact);
        const glm::dmat4 inv = glm::inverse(glm::dmat4(m));
        const glm::dmat3 nrm = glm::transpose(glm::inverse(glm::dmat3(glm::dmat4(m))));
        Tally t = checkPixels(s, f, [&](int, int, const DRay& ray) -> std::optional<Expected> {
            glm::dvec3 o = glm::dvec3(inv * glm::dvec4(ray.o, 1)), d = glm::dvec3(inv * glm::dvec4(ray.d, 0));
            glm::dvec3 nObj;
            double th;
            if (shape == 0) {
                auto hit = traceTorus(1.0, 0.4, o, d, ray.tNear, ray.tFar);
                if (!hit) return std::nullopt;
                th = *hit;
                glm::dvec3 p = o + th * d;
                double rho = std::sqrt(p.x * p.x + p.z * p.z);
                nObj = glm::normalize(p - glm::dvec3(p.x, 0, p.z) * (1.0 / rho));
            } else {
                auto hit = hitCylinder(0.8, 0.8, true, o, d, ray.tNear, ray.tFar);
                if (!hit) return std::nullopt;
                th = hit->t;
                glm::dvec3 p = o + th * d;
                double rho = std::sqrt(p.x * p.x + p.z * p.z);
                if (hit->part == 0) nObj = glm::dvec3(p.x / rho, 0, p.z / rho);
                else nObj = glm::dvec3(0, hit->part == 1 ? 1 : -1, 0);
                if (std::abs(std::abs(p.y) - 0.8) < 0.03 && std::abs(rho - 0.8) < 0.03) return std::nullopt; // the rim
            }
            glm::dvec3 N = glm::normalize(nrm * nObj);
            if (std::abs(glm::dot(N, ray.d)) < 0.25) return std::nullopt; // grazing
            return Expected{ray.o + th * ray.d, N, glm::dvec2(0)}; // uv not held here
        });
        SCOPED_TRACE(shape == 0 ? "torus" : "cylinder");
        EXPECT_GT(t.pixels, 200);
        EXPECT_LE(t.depth, 1e-5);
        EXPECT_LE(t.normal, 1e-4);
    }
}

TEST(AnalyticCylinder, MatchesClosedFormWithAndWithoutCaps) {
    for (bool caps : {true, false}) {
        core::Scene s = litScene(96, 72);
        glm::mat4 m = cylinderTransform();
        s.objects.push_back(cylinderObject(m, 12, 2, caps));
        core::Frame f = renderMode(s, core::ShadingMode::Exact);
        const double radius = 0.8, h = 0.8;
        glm::dmat4 inv = glm::inverse(glm::dmat4(m));
        glm::dmat3 nrm = glm::transpose(glm::inverse(glm::dmat3(glm::dmat4(m))));
        int parts[3] = {0, 0, 0}, inside = 0;
        Tally t = checkPixels(s, f, [&](int, int, const DRay& ray) -> std::optional<Expected> {
            glm::dvec3 o = glm::dvec3(inv * glm::dvec4(ray.o, 1)), d = glm::dvec3(inv * glm::dvec4(ray.d, 0));
            auto hit = hitCylinder(radius, h, caps, o, d, ray.tNear, ray.tFar);
            if (!hit) return std::nullopt;
            glm::dvec3 p = o + hit->t * d;
            double rho = std::sqrt(p.x * p.x + p.z * p.z);
            glm::dvec3 nObj = hit->part == 0 ? glm::dvec3(p.x / rho, 0, p.z / rho)
                                             : glm::dvec3(0, hit->part == 1 ? 1 : -1, 0);
            glm::dvec3 N = glm::normalize(nrm * nObj);
            if (std::abs(glm::dot(N, ray.d)) < 0.25) return std::nullopt;
            // Away from the rim, where side and cap meet (a pixel there may see either).
            if (std::abs(std::abs(p.y) - h) < 0.03 && std::abs(rho - radius) < 0.03) return std::nullopt;
            glm::dvec2 uv = hit->part == 0 ? glm::dvec2(wrapTurns(std::atan2(-p.z, p.x)), (p.y + h) / (2 * h))
                                           : glm::dvec2(0.5 + 0.5 * p.x / radius,
                                                        0.5 - 0.5 * (hit->part == 1 ? 1 : -1) * p.z / radius);
            if (hit->part == 0 && nearSeam(uv.x)) return std::nullopt;
            ++parts[hit->part];
            inside += glm::dot(N, ray.d) > 0 ? 1 : 0; // the inside of the tube, seen through its end
            return Expected{ray.o + hit->t * ray.d, N, uv};
        });
        SCOPED_TRACE(caps ? "caps" : "open tube");
        EXPECT_GT(parts[0], 300);
        if (caps) {
            EXPECT_GT(parts[1] + parts[2], 100);
        } else {
            EXPECT_EQ(parts[1] + parts[2], 0);
            EXPECT_GT(inside, 50);
        }
        EXPECT_GT(t.pixels, 600);
        EXPECT_LE(t.depth, 1e-5);
        EXPECT_LE(t.normal, 1e-5);
        EXPECT_LE(t.uv, 1e-5);
        EXPECT_LE(t.colour, 1e-5);
    }
}

// Rays through the hole, parallel to the axis or slanted, never hit; rays that graze the top of
// the tube or its outer equator from outside never hit, and from just inside hit where the
// closed form says.
TEST(AnalyticTorus, DistantEyeFindsTheEntryNearTheOuterEquator) {
    // An eye 1e5 away aimed at points of the tube near its outer equator, where the torus touches
    // its bounding sphere: the first root must be the entry (the chord of the bounding sphere, if
    // computed as b^2 - c, was 1e-6 off and the solver started inside the tube, returning the exit).
    const double R = 1.0, r = 0.4;
    const glm::dvec3 eye(0, 3e4, 1e5);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u01(0, 1);
    int checked = 0;
    for (int i = 0; i < 4000; ++i) {
        double phi = kTwoPi * u01(rng), theta = 0.3 * (u01(rng) - 0.5); // near the outer equator
        glm::dvec3 target((R + r * std::cos(theta)) * std::cos(phi), r * std::sin(theta),
                          (R + r * std::cos(theta)) * std::sin(phi));
        glm::dvec3 d = glm::normalize(target - eye);
        bool undecided = false;
        std::optional<double> oracle = traceTorus(R, r, eye + (glm::length(target - eye) - 3) * d, d, 0, 10, &undecided);
        if (!oracle) continue;
        double t;
        ASSERT_TRUE(rt::intersectTorus(R, r, eye, d, 0, 1e30, t)) << i;
        EXPECT_NEAR(t, glm::length(target - eye) - 3 + *oracle, 1e-6) << "ray " << i << " phi " << phi;
        ++checked;
    }
    EXPECT_GT(checked, 1000);
}

TEST(AnalyticTorus, HoleAndGrazingRays) {
    const double R = 1.0, r = 0.4, inf = 1e30;
    double t;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u01(0, 1);
    for (int i = 0; i < 2000; ++i) {
        // Axis-parallel rays through the hole (rho < R - r), from above and below.
        double rho = (R - r) * std::sqrt(u01(rng)) * (1 - 1e-9), phi = kTwoPi * u01(rng);
        glm::dvec3 o(rho * std::cos(phi), 5, rho * std::sin(phi));
        EXPECT_FALSE(rt::intersectTorus(R, r, o, {0, -1, 0}, 0, inf, t)) << "hole ray at rho " << rho;
        o.y = -5;
        EXPECT_FALSE(rt::intersectTorus(R, r, o, {0, 2, 0}, 0, inf, t)) << "hole ray at rho " << rho;
        // Slanted rays through the centre of the hole: in the plane of the axis and the ray the tube
        // is two discs of radius r at distance R, R cos(tilt) from the ray, so tilts from the axis
        // below acos(r / R) clear the tube.
        double tilt = std::acos(r / R) * 0.95 * u01(rng);
        glm::dvec3 dir(std::sin(tilt) * std::cos(phi), -std::cos(tilt), std::sin(tilt) * std::sin(phi));
        EXPECT_FALSE(rt::intersectTorus(R, r, -10.0 * dir, dir, 0, inf, t)) << "slanted hole ray, tilt " << tilt;
        // Axis-parallel rays over the tube (R - r < rho < R + r) hit at y = sqrt(r^2 - (rho - R)^2).
        double rt_ = R - r + 2 * r * (0.001 + 0.998 * u01(rng));
        glm::dvec3 top(rt_ * std::cos(phi), 5, rt_ * std::sin(phi));
        ASSERT_TRUE(rt::intersectTorus(R, r, top, {0, -1, 0}, 0, inf, t)) << "rho " << rt_;
        double yHit = std::sqrt(r * r - (rt_ - R) * (rt_ - R));
        EXPECT_NEAR(t, 5 - yHit, 1e-9) << "rho " << rt_;
    }
    for (double delta = 1e-3; delta >= 1e-12; delta /= 10) {
        // Horizontal rays over the top of the tube (y = r + delta) along x, through z = 0: no hit.
        EXPECT_FALSE(rt::intersectTorus(R, r, {-5, r + delta, 0}, {1, 0, 0}, 0, inf, t)) << delta;
        // Tangent to the outer equator from outside (z = R + r + delta): no hit.
        EXPECT_FALSE(rt::intersectTorus(R, r, {-5, 0, R + r + delta}, {1, 0, 0}, 0, inf, t)) << delta;
        // Parallel to the axis just inside the hole (rho = R - r - delta), grazing the inner
        // equator, and just outside the outer one (rho = R + r + delta): no hit.
        EXPECT_FALSE(rt::intersectTorus(R, r, {R - r - delta, 5, 0}, {0, -1, 0}, 0, inf, t)) << delta;
        EXPECT_FALSE(rt::intersectTorus(R, r, {0, -5, R + r + delta}, {0, 1, 0}, 0, inf, t)) << delta;
        if (delta < 1e-8) continue; // a nearly double root: either answer is right
        // Just inside: the hit at x = -sqrt((R + r)^2 - z^2).
        double z = R + r - delta;
        ASSERT_TRUE(rt::intersectTorus(R, r, {-5, 0, z}, {1, 0, 0}, 0, inf, t)) << delta;
        EXPECT_NEAR(t, 5 - std::sqrt((R + r) * (R + r) - z * z), 1e-6) << delta;
        double y = r - delta; // over the top, just inside: rho = R -+ sqrt(r^2 - y^2) on the z = 0 line
        ASSERT_TRUE(rt::intersectTorus(R, r, {-5, y, 0}, {1, 0, 0}, 0, inf, t)) << delta;
        EXPECT_NEAR(t, 5 - (R + std::sqrt(r * r - y * y)), 1e-6) << delta;
    }
}

// Random rays against the sphere-tracing oracle: every hit is on the surface where the oracle
// finds the first crossing, and no ray the oracle sees miss is reported as a hit.
TEST(AnalyticTorus, RandomRaysAgreeWithSphereTracing) {
    const double R = 1.0, r = 0.3;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    int hits = 0, misses = 0;
    for (int i = 0; i < 3000; ++i) {
        glm::dvec3 o(u(rng), u(rng), u(rng));
        o = glm::normalize(o) * (3 + 20 * std::abs(u(rng)));
        glm::dvec3 aim(1.4 * u(rng), 0.4 * u(rng), 1.4 * u(rng));
        glm::dvec3 d = (aim - o) * (0.5 + std::abs(u(rng))); // not unit
        bool undecided;
        auto expect = traceTorus(R, r, o, d, 0, 1e30, &undecided);
        if (undecided) continue;
        double t;
        bool got = rt::intersectTorus(R, r, o, d, 0, 1e30, t);
        if (!expect) {
            EXPECT_FALSE(got) << "false hit, ray " << i;
            ++misses;
            continue;
        }
        ++hits;
        ASSERT_TRUE(got) << "missed hit, ray " << i;
        EXPECT_NEAR(t * glm::length(d), *expect * glm::length(d), 1e-9) << "ray " << i;
        EXPECT_LT(std::abs(torusDistance(R, r, o + t * d)), 1e-12) << "ray " << i;
    }
    EXPECT_GT(hits, 800);
    EXPECT_GT(misses, 800);
}

// The 16-lane torus intersection is the one-ray function bit for bit, lane by lane: random rays
// from near and far (some inside the tube or the hole, some cut by tNear or tFar), axis-parallel
// rays through the hole, horizontal rays grazing the top of the tube (dir.y = 0), zero and NaN
// directions, and lanes left out.
TEST(AnalyticTorus, SixteenLanesAreTheOneRayFunctionBitForBit) {
    const double R = 1.0, r = 0.35;
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(-1, 1);
    int hits = 0, lanes = 0;
    // Every build of the packet (rt::packetWidth: 8 lanes with AVX2, 4 with SSE2) the CPU runs.
    for (int width : {4, 8}) {
        rt::limitPacketWidth(width);
        for (int packet = 0; packet < 4000; ++packet) {
            rt::TorusRays16 rays{};
            for (int k = 0; k < 16; ++k) {
                glm::dvec3 o, d;
                const int family = (packet + k) % 6;
                if (family == 0) { // from anywhere up to 1e4 away, at the torus
                    o = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))) * std::pow(10.0, 4 * std::abs(u(rng)));
                    d = (glm::dvec3(1.4 * u(rng), 0.4 * u(rng), 1.4 * u(rng)) - o) * (0.5 + std::abs(u(rng)));
                } else if (family == 1) { // from inside the bounding sphere, any direction
                    o = glm::dvec3(1.3 * u(rng), 0.5 * u(rng), 1.3 * u(rng));
                    d = glm::dvec3(u(rng), u(rng), u(rng));
                } else if (family == 2) { // down through the hole or the tube
                    o = glm::dvec3(1.4 * u(rng), 5, 1.4 * u(rng));
                    d = glm::dvec3(0, -1, 0);
                } else if (family == 3) { // horizontal, grazing the top of the tube
                    o = glm::dvec3(-5, r + 1e-6 * u(rng), 0.3 * u(rng));
                    d = glm::dvec3(1, 0, 0.1 * u(rng));
                } else if (family == 4) { // degenerate directions
                    o = glm::dvec3(0, 0, 3);
                    d = k % 2 ? glm::dvec3(0) : glm::dvec3(std::nan(""), 0, -1);
                } else { // a random ray, cut short
                    o = glm::dvec3(3 * u(rng), u(rng), 3 + u(rng));
                    d = glm::dvec3(0.3 * u(rng), 0.3 * u(rng), -1);
                }
                rays.ox[k] = o.x, rays.oy[k] = o.y, rays.oz[k] = o.z;
                rays.dx[k] = d.x, rays.dy[k] = d.y, rays.dz[k] = d.z;
                rays.tNear[k] = family == 5 ? 2.5 + u(rng) : 0.0;
                rays.tFar[k] = family == 5 ? 3.5 + u(rng) : 1e30;
                rays.active[k] = (packet * 7 + k) % 11 != 0; // some lanes left out
            }
            alignas(64) int32_t hit[16];
            alignas(64) double t[16];
            rt::intersectTorus16(R, r, rays, hit, t);
            for (int k = 0; k < 16; ++k) {
                if (!rays.active[k]) {
                    EXPECT_EQ(hit[k], 0) << "a lane left out hit, " << width << " lanes, packet " << packet << " lane " << k;
                    continue;
                }
                double tOne = 0;
                const bool one = rt::intersectTorus(R, r, {rays.ox[k], rays.oy[k], rays.oz[k]},
                                                    {rays.dx[k], rays.dy[k], rays.dz[k]}, rays.tNear[k], rays.tFar[k], tOne);
                ASSERT_EQ(hit[k] != 0, one) << width << " lanes, packet " << packet << " lane " << k;
                if (one) {
                    ASSERT_EQ(t[k], tOne) << width << " lanes, packet " << packet << " lane " << k;
                }
                hits += one;
                ++lanes;
            }
        }
    }
    rt::limitPacketWidth(0);
    EXPECT_GT(hits, lanes / 5);
    EXPECT_LT(hits, lanes * 4 / 5);
}

// Rays aimed at the rim, where the side meets a cap, always hit (no crack between the two tests),
// and rays along the axis of an open tube pass through it.
TEST(AnalyticCylinder, RimIsClosedAndOpenTubeIsOpen) {
    const double radius = 0.7, h = 0.9;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    double t;
    rt::CylinderPart part;
    for (int i = 0; i < 2000; ++i) {
        double phi = M_PI * u(rng);
        int side = i % 2 ? 1 : -1;
        glm::dvec3 rim(radius * std::cos(phi), side * h, radius * std::sin(phi));
        glm::dvec3 from = rim + glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))) * 4.0;
        glm::dvec3 d = rim - from;
        double expectT = 1.0;
        // The segment from `from` to the rim may cross the cylinder earlier: then that is the hit.
        auto first = hitCylinder(radius, h, true, from, d, 0, 1.0 - 1e-9);
        if (first) expectT = first->t;
        ASSERT_TRUE(rt::intersectCylinder(radius, h, true, from, d, 0, 2.0, t, part)) << "rim ray " << i;
        EXPECT_NEAR(t, expectT, 1e-9) << "rim ray " << i;
    }
    for (int i = 0; i < 500; ++i) {
        double rho = radius * std::sqrt(std::abs(u(rng))) * (1 - 1e-9), phi = M_PI * u(rng);
        glm::dvec3 o(rho * std::cos(phi), 5, rho * std::sin(phi));
        EXPECT_FALSE(rt::intersectCylinder(radius, h, false, o, {0, -1, 0}, 0, 1e30, t, part));
        ASSERT_TRUE(rt::intersectCylinder(radius, h, true, o, {0, -1, 0}, 0, 1e30, t, part));
        EXPECT_EQ(part, rt::CylinderPart::Top);
        EXPECT_NEAR(t, 5 - h, 1e-12);
    }
    // Grazing the side from outside (x = radius + delta) never hits, open or closed.
    for (double delta = 1e-3; delta >= 1e-12; delta /= 10)
        for (bool caps : {true, false})
            EXPECT_FALSE(rt::intersectCylinder(radius, h, caps, {radius + delta, 0, -5}, {0, 0, 1}, 0, 1e30, t, part));
}

// The analytic (s, t) is the tessellations' own: at every vertex core's uv functions give the
// vertex's uv (a seam vertex, s or t = 1, is the same point as 0).
TEST(AnalyticUv, SameParameterizationAsTheTessellations) {
    auto close = [](glm::vec2 a, glm::vec2 b) {
        glm::vec2 d = glm::abs(a - b);
        d = glm::min(d, glm::abs(d - 1.0f)); // across a seam
        return std::max(d.x, d.y);
    };
    core::Mesh torus = core::makeTorus(1.5f, 0.5f, 24, 10);
    for (size_t i = 0; i < torus.positions.size(); ++i)
        EXPECT_LE(close(core::torusUv(glm::dvec3(torus.positions[i]), 1.5), torus.uvs[i]), 1e-6f) << i;
    core::Mesh cyl = core::makeCylinder(0.75f, 2.5f, 20, 3, true);
    const size_t side = 21 * 4;
    for (size_t i = 0; i < cyl.positions.size(); ++i) {
        glm::dvec3 p(cyl.positions[i]);
        glm::vec2 uv = i < side ? core::cylinderSideUv(p, 1.25) : core::cylinderCapUv(p, 0.75, p.y > 0 ? 1 : -1);
        EXPECT_LE(close(uv, cyl.uvs[i]), 1e-6f) << i;
    }
}

// RMS colour difference between mesh `phong` and `exact` over the pixels both cover whose eight
// neighbours are covered in both too (the silhouette is coverage, not shading), and whose eight
// neighbours have normals within 25 degrees of the pixel's in both images: the crease where a
// cylinder's side meets its cap is, like a silhouette, a place where the mesh's outline (a
// polygon) and the true one (an ellipse) put different surfaces at a pixel. There the error of a
// pixel does not shrink, only the number of such pixels does (as the chord's sagitta, 1 / n^2
// per unit of rim: the RMS over the image falls as 1 / sqrt(n), 1.4x per doubling, measured).
double phongError(core::Scene s, core::Object obj) {
    s.objects = {std::move(obj)};
    core::Frame ex = renderMode(s, core::ShadingMode::Exact), ph = renderMode(s, core::ShadingMode::Phong);
    double sum = 0;
    size_t n = 0;
    for (int y = 1; y + 1 < s.height; ++y)
        for (int x = 1; x + 1 < s.width; ++x) {
            bool inside = true;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    size_t j = size_t(y + dy) * size_t(s.width) + size_t(x + dx);
                    size_t c = size_t(y) * size_t(s.width) + size_t(x);
                    inside = inside && ex.object[j] == 1 && ph.object[j] == 1 &&
                             glm::dot(ex.normal[j], ex.normal[c]) > 0.9f && glm::dot(ph.normal[j], ph.normal[c]) > 0.9f;
                }
            if (!inside) continue;
            size_t i = size_t(y) * size_t(s.width) + size_t(x);
            glm::vec3 d = glm::vec3(ex.color[i]) - glm::vec3(ph.color[i]);
            sum += double(glm::dot(d, d));
            ++n;
        }
    EXPECT_GT(n, size_t(s.width * s.height / 10));
    return std::sqrt(sum / double(3 * n));
}

// Mesh `phong` approaches `exact` as segments and rings double: the chord's distance to the
// surface and the interpolated normal's error both shrink as the square of the facet size, so
// the error falls about 4x per doubling; at least 3x is required over four doublings.
TEST(AnalyticConvergence, MeshPhongApproachesExactTorusAndCylinder) {
    core::Scene s = litScene(128, 96);
    s.materials[0].shininess = 20;
    double prevT = 0, prevC = 0;
    for (int k = 0; k <= 4; ++k) {
        int f = 1 << k;
        double et = phongError(s, torusObject(torusTransform(), 16 * f, 8 * f));
        double ec = phongError(s, cylinderObject(cylinderTransform(), 12 * f, 1, true));
        std::printf("segments x%d: torus rmse %.3e, cylinder rmse %.3e\n", f, et, ec);
        if (k > 0) {
            EXPECT_GE(prevT / et, 3.0) << "torus, doubling " << k;
            EXPECT_GE(prevC / ec, 3.0) << "cylinder, doubling " << k;
        }
        prevT = et;
        prevC = ec;
    }
}

// The double root the intersection callback hands to shading through Embree's float hit (tfar,
// plus the rest in u, the part in v) comes back within 1e-14 relative, for roots from 1e-6 to
// 1e6 and every cylinder part; a float tfar alone would be off by up to 6e-8.
TEST(AnalyticStoredRoot, TheDoubleRootSurvivesEmbreesFloatHit) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> e(-6, 6);
    double worstStored = 0, worstFloat = 0;
    for (int i = 0; i < 100000; ++i) {
        const double t = std::pow(10.0, e(rng));
        const int part = i % 3;
        const rt::StoredRoot s = rt::storeRoot(t, part);
        ASSERT_EQ(rt::storedPart(s.v), part);
        worstStored = std::max(worstStored, std::abs(rt::storedRoot(s.t, s.u) - t) / t);
        worstFloat = std::max(worstFloat, std::abs(double(s.t) - t) / t);
    }
    EXPECT_LE(worstStored, 1e-14);
    EXPECT_GT(worstFloat, 1e-8); // what the stored rest recovers
}

} // namespace
