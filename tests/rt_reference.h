#pragma once
// Independent double-precision references for the ray caster's tests: the camera ray, ray-sphere
// and ray-triangle intersection, and the shading model of docs/shading-model.md, written again
// from the spec (not calling core::shade), so that a test compares two separate derivations.
#include <cmath>
#include <optional>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "core/scene.h"
#include "core/shapes.h"
#include "test_support.h"

namespace rtref {

struct DRay {
    glm::dvec3 o{0}, d{0}; // d unit
    double tNear = 0, tFar = 0;
};

// The ray through continuous pixel position (px, py) (y downwards), built from the spec's camera
// definition: the lookAt basis and a vertical field of view.
inline DRay cameraRay(const core::Camera& c, int w, int h, double px, double py) {
    glm::dvec3 eye(c.eye), f = glm::normalize(glm::dvec3(c.target) - eye);
    glm::dvec3 right = glm::normalize(glm::cross(f, glm::dvec3(c.up)));
    glm::dvec3 up = glm::cross(right, f);
    double th = std::tan(double(c.fovy) * M_PI / 360.0);
    double x = (2.0 * px / w - 1.0) * th * w / h, y = (1.0 - 2.0 * py / h) * th;
    glm::dvec3 dir = f + x * right + y * up;
    double len = glm::length(dir);
    return {eye, dir / len, double(c.near) * len, double(c.far) * len};
}

// Nearest t in [tNear, tFar] of the ellipsoid `s` (object-space sphere through worldFromObject).
inline std::optional<double> hitSphere(const core::AnalyticSphere& s, const DRay& r) {
    glm::dmat4 inv = glm::inverse(glm::dmat4(s.worldFromObject));
    glm::dvec3 o = glm::dvec3(inv * glm::dvec4(r.o, 1)) - glm::dvec3(s.center);
    glm::dvec3 d = glm::dvec3(inv * glm::dvec4(r.d, 0));
    double a = glm::dot(d, d), b = 2 * glm::dot(o, d), c = glm::dot(o, o) - double(s.radius) * s.radius;
    double disc = b * b - 4 * a * c;
    if (disc < 0) return std::nullopt;
    double t0 = (-b - std::sqrt(disc)) / (2 * a), t1 = (-b + std::sqrt(disc)) / (2 * a);
    if (t0 >= r.tNear && t0 <= r.tFar) return t0;
    if (t1 >= r.tNear && t1 <= r.tFar) return t1;
    return std::nullopt;
}

// Outward unit normal of the ellipsoid at world point p.
inline glm::dvec3 sphereNormal(const core::AnalyticSphere& s, const glm::dvec3& p) {
    glm::dmat4 m(s.worldFromObject);
    glm::dvec3 q = glm::dvec3(glm::inverse(m) * glm::dvec4(p, 1)) - glm::dvec3(s.center);
    return glm::normalize(glm::transpose(glm::inverse(glm::dmat3(m))) * q);
}

struct DComponents {
    glm::dvec3 ambient{0}, diffuse{0}, specular{0}, emission{0};
    glm::dvec3 total() const { return ambient + diffuse + specular + emission; }
};

// The model of the spec in double: N unit (already flipped), V unit, ka/kd with the texture applied.
inline DComponents shadeRef(const std::vector<core::Light>& lights, core::SpecularModel model, glm::dvec3 P,
                            glm::dvec3 N, glm::dvec3 V, glm::dvec3 ka, glm::dvec3 kd, glm::dvec3 ks, glm::dvec3 ke,
                            double f) {
    DComponents out;
    out.emission = ke;
    for (const core::Light& l : lights) {
        if (l.type == core::LightType::Ambient) {
            out.ambient += ka * glm::dvec3(l.color);
            continue;
        }
        glm::dvec3 L;
        double att = 1, spot = 1;
        if (l.type == core::LightType::Distant) {
            L = -glm::normalize(glm::dvec3(l.direction));
        } else {
            glm::dvec3 toL = glm::dvec3(l.position) - P;
            double dist = glm::length(toL);
            L = toL / dist;
            att = 1.0 / (l.attenuation.x + l.attenuation.y * dist + l.attenuation.z * dist * dist);
            if (l.type == core::LightType::Spot) {
                double c = glm::dot(-L, glm::normalize(glm::dvec3(l.direction)));
                double ci = std::cos(double(l.innerAngle) * M_PI / 180), co = std::cos(double(l.outerAngle) * M_PI / 180);
                if (c < co) spot = 0;
                else if (c >= ci) spot = 1;
                else spot = (c - co) / (ci - co);
                if (l.exponent > 0 && spot > 0) spot *= std::pow(c, double(l.exponent));
            }
        }
        double nl = glm::dot(N, L);
        glm::dvec3 diff = kd * glm::dvec3(l.diffuse) * std::max(nl, 0.0);
        double base = model == core::SpecularModel::Phong ? glm::dot(2 * nl * N - L, V)
                                                          : glm::dot(N, glm::normalize(L + V));
        double s = (nl > 0 && base > 0) ? std::pow(base, f) : 0.0;
        out.diffuse += att * spot * diff;
        out.specular += att * spot * ks * glm::dvec3(l.specular) * s;
    }
    return out;
}

inline DComponents shadeRef(const core::Scene& sc, const core::Material& m, glm::dvec3 P, glm::dvec3 N,
                            glm::dvec3 V, glm::dvec3 tex = glm::dvec3(1)) {
    return shadeRef(sc.lights, sc.specularModel, P, N, V, glm::dvec3(m.ambient) * tex, glm::dvec3(m.diffuse) * tex,
                    glm::dvec3(m.specular), glm::dvec3(m.emission), double(m.shininess));
}

// Ray-triangle in double: t and barycentrics (b0, b1, b2) when the ray hits inside.
struct TriHit {
    double t, b0, b1, b2;
};
inline std::optional<TriHit> hitTriangle(const DRay& r, glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2) {
    glm::dvec3 n = glm::cross(p1 - p0, p2 - p0);
    double den = glm::dot(n, r.d);
    if (den == 0) return std::nullopt;
    double t = glm::dot(n, p0 - r.o) / den;
    glm::dvec3 p = r.o + t * r.d;
    double area = glm::dot(n, n);
    // Signed sub-triangle areas over the whole: the weights of p1 and p2.
    double b1 = glm::dot(glm::cross(p - p0, p2 - p0), n) / area;
    double b2 = glm::dot(glm::cross(p1 - p0, p - p0), n) / area;
    double b0 = 1 - b1 - b2;
    if (b0 < 0 || b1 < 0 || b2 < 0 || t < r.tNear || t > r.tFar) return std::nullopt;
    return TriHit{t, b0, b1, b2};
}

// A scene with the camera on +Z looking at the origin (core::Camera's default: eye (0, 0, 5), up +Y,
// near 0.1, far 100) with a 40 degree field of view, no lights, one material (index 0).
inline core::Scene baseScene(int w, int h) {
    core::Scene s;
    s.width = w;
    s.height = h;
    s.background = {0.1f, 0.2f, 0.3f};
    s.camera.fovy = 40;
    core::Material m;
    m.name = "test";
    m.ambient = {0.3f, 0.2f, 0.1f};
    m.diffuse = {0.6f, 0.5f, 0.4f};
    m.specular = {0.5f, 0.45f, 0.4f};
    m.emission = {0.05f, 0.0f, 0.02f};
    m.shininess = 40;
    s.materials.push_back(m);
    return s;
}

// An analytic sphere object (with its tessellation, world space) using material 0.
inline core::Object sphereObject(const glm::mat4& worldFromObject, int segments = 64, int rings = 32) {
    core::Object obj;
    obj.shape = core::Shape::Sphere;
    obj.sphere = core::AnalyticSphere{glm::vec3(0), 1.0f, worldFromObject};
    obj.mesh = core::makeSphere(glm::vec3(0), 1.0f, segments, rings);
    core::transformMesh(obj.mesh, worldFromObject);
    obj.material = 0;
    return obj;
}

using testutil::ambientLight;
inline core::Light pointLight(glm::vec3 p, glm::vec3 att = {1, 0.05f, 0.01f}) {
    core::Light l;
    l.type = core::LightType::Point;
    l.position = p;
    l.diffuse = {0.9f, 0.8f, 0.7f};
    l.specular = {1.0f, 0.9f, 0.8f};
    l.attenuation = att;
    core::finalizeLight(l);
    return l;
}
inline core::Light spotLight(glm::vec3 p, glm::vec3 target, float inner, float outer, float exponent) {
    core::Light l;
    l.type = core::LightType::Spot;
    l.position = p;
    l.direction = target - p;
    l.innerAngle = inner;
    l.outerAngle = outer;
    l.exponent = exponent;
    l.diffuse = {1.0f, 0.9f, 0.8f};
    l.specular = {0.8f, 0.9f, 1.0f};
    l.attenuation = {1, 0.02f, 0.0f};
    core::finalizeLight(l);
    return l;
}
inline core::Light distantLight(glm::vec3 dir) {
    core::Light l;
    l.type = core::LightType::Distant;
    l.direction = dir;
    l.diffuse = {0.7f, 0.8f, 0.9f};
    l.specular = {0.6f, 0.6f, 0.6f};
    core::finalizeLight(l);
    return l;
}

// The unit sphere, lit by an ambient light, seen from z = 1.5 with the near plane at z = 0.5: the
// plane cuts it, so its inside faces the viewer (32 x 32).
inline core::Scene nearCutSphereScene() {
    core::Scene s = baseScene(32, 32);
    s.lights.push_back(ambientLight({1, 1, 1}));
    s.camera.eye = {0, 0, 1.5f};
    s.camera.near = 1.0f;
    s.objects.push_back(sphereObject(glm::mat4(1)));
    return s;
}

// The ray caster shades untextured hits as packets in float and textured ones one by one in
// double: material 0 with a white texture (T = 1 everywhere, the same image) takes the double path.
inline void useOneByOnePath(core::Scene& s, bool oneByOne) {
    s.textures.clear();
    s.materials[0].texture = -1;
    if (!oneByOne) return;
    s.textures.push_back(core::makeChecker({2, 2}, glm::vec3(1), glm::vec3(1), {4, 4}));
    s.materials[0].texture = 0;
}

} // namespace rtref
