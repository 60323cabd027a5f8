// The ray caster's integrator: coherent 16-wide primary packets over 4x4 pixel blocks in TBB
// tiles, then the shading mode asked for at every hit (docs/shading-model.md).
#include "rt/render.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "core/camera.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/progress.h"
#include "core/shapes.h"
#include "core/texture.h"
#include "rt/analytic.h"
#include "rt/embree_scene.h"

namespace rt {

namespace {

constexpr int kBlock = 4;      // a 4x4 pixel block is one 16-wide packet
constexpr int kTileBlocks = 4; // a tile is 4x4 blocks (16x16 pixels), the unit of TBB work

// core::cameraRay with the view basis computed once per render: the same double operations in the
// same order, so the same rays bit for bit, without a tan() and two normalizations per ray.
struct PixelCamera {
    glm::vec3 eyeF{0};
    glm::dvec3 f{0}, s{0}, u{0};
    double tanHalf = 0, aspect = 1, near = 0, far = 0;
    int width = 1, height = 1;

    PixelCamera(const core::Camera& camera, int w, int h) : width(w), height(h) {
        glm::dvec3 eye(camera.eye);
        eyeF = camera.eye;
        f = glm::normalize(glm::dvec3(camera.target) - eye);
        s = glm::normalize(glm::cross(f, glm::dvec3(camera.up)));
        u = glm::cross(s, f);
        tanHalf = std::tan(glm::radians(double(camera.fovy)) * 0.5);
        aspect = double(w) / double(h);
        near = double(camera.near);
        far = double(camera.far);
    }

    // The direction f + s * (ndcX ...) + u * (ndcY ...) splits into a term per pixel column and one
    // per row, added in the same order: tabulated once per render (RayTables), they leave two
    // divisions and the length per ray, with the same result bit for bit.
    glm::dvec3 columnTerm(float px) const { // continuous pixel position x
        double ndcX = 2.0 * double(px) / double(width) - 1.0;
        return f + s * (ndcX * tanHalf * aspect);
    }
    glm::dvec3 rowTerm(float py) const { // continuous pixel position y, downwards
        double ndcY = 1.0 - 2.0 * double(py) / double(height);
        return u * (ndcY * tanHalf);
    }
    core::Ray ray(float px, float py) const { return fromTerms(columnTerm(px), rowTerm(py)); }
    core::Ray fromTerms(const glm::dvec3& column, const glm::dvec3& row) const {
        glm::dvec3 d = column + row;
        double len = glm::length(d);
        core::Ray r;
        r.origin = eyeF;
        r.dir = glm::vec3(d / len);
        r.tNear = float(near * len);
        r.tFar = float(far * len);
        return r;
    }
};

// columnTerm/rowTerm of every pixel column and row at each sub-pixel offset of the strata, and at
// the pixel centre (offset index `strata`, used for the centre packet of an even grid).
struct RayTables {
    int width = 0, height = 0;
    std::vector<glm::dvec3> columns; // [offset * width + x]
    std::vector<glm::dvec3> rows;    // [offset * height + y]

    RayTables(const PixelCamera& camera, int strata) : width(camera.width), height(camera.height) {
        columns.resize(size_t(strata + 1) * size_t(width));
        rows.resize(size_t(strata + 1) * size_t(height));
        for (int i = 0; i <= strata; ++i) {
            float o = offset(i, strata);
            for (int x = 0; x < width; ++x) columns[size_t(i) * size_t(width) + size_t(x)] = camera.columnTerm(float(x) + o);
            for (int y = 0; y < height; ++y) rows[size_t(i) * size_t(height) + size_t(y)] = camera.rowTerm(float(y) + o);
        }
    }
    // The sub-pixel offset of stratum i of `strata` (i == strata: the centre).
    static float offset(int i, int strata) { return i == strata ? 0.5f : (float(i) + 0.5f) / float(strata); }
    const glm::dvec3* column(int i) const { return columns.data() + size_t(i) * size_t(width); }
    const glm::dvec3* row(int i) const { return rows.data() + size_t(i) * size_t(height); }
};

// One shaded sample (a ray's worth of every AOV).
struct Sample {
    core::Components c;
    glm::vec3 normal{0}; // world space, after the two-sided flip
    float depth = 0;     // view-space depth
    uint32_t object = 0; // object index + 1
    glm::vec2 uv{0};
    bool hit = false;
};

struct Context {
    const core::Scene& scene;
    const RenderOptions& options;
    const EmbreeScene& embree;
    PixelCamera camera;
    RayTables rays;
    glm::dvec3 eye{0};
    glm::dvec3 forward{0}; // unit view axis, world space
    core::Material defaultMaterial;
    float shadowEpsilon = 1e-4f; // world units: offset of shadow-ray origins off the surface
};

// Moller-Trumbore in double: where the line o + t d meets the plane of triangle (p0, p1, p2), with
// barycentrics (b1, b2) of p1 and p2. No range checks, so it also extends the triangle's plane for
// the differential rays. False when the line is parallel to the plane.
bool planeHit(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& p0, const glm::dvec3& p1,
              const glm::dvec3& p2, double& t, double& b1, double& b2) {
    glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    glm::dvec3 pv = glm::cross(d, e2);
    double det = glm::dot(e1, pv);
    if (det == 0.0 || !std::isfinite(det)) return false;
    double inv = 1.0 / det;
    glm::dvec3 tv = o - p0;
    b1 = glm::dot(tv, pv) * inv;
    glm::dvec3 qv = glm::cross(tv, e1);
    b2 = glm::dot(d, qv) * inv;
    t = glm::dot(e2, qv) * inv;
    return true;
}

// The shading model, optionally with per-light visibility (shadow rays). With visible == nullptr
// this is core::shade itself; otherwise the same sums with the hidden lights left out.
core::Components shadeLights(const Context& ctx, const core::SurfacePoint& p, const uint8_t* visible) {
    const std::vector<core::Light>& lights = ctx.scene.lights;
    if (!visible) return core::shade(lights, ctx.scene.specularModel, p);
    core::Components out;
    out.emission = p.ke;
    core::SurfacePoint q = p;
    q.ka = glm::vec3(0);
    q.ke = glm::vec3(0);
    for (size_t i = 0; i < lights.size(); ++i) {
        const core::Light& light = lights[i];
        if (light.type == core::LightType::Ambient) {
            out.ambient += p.ka * light.color;
            continue;
        }
        if (!visible[i]) continue;
        core::Components one = core::shade(std::span<const core::Light>(&light, 1), ctx.scene.specularModel, q);
        out.diffuse += one.diffuse;
        out.specular += one.specular;
    }
    return out;
}

// Shadow rays from P (world space) to every non-ambient light: visible[i] = 1 when nothing lies
// between. ng: the geometric normal (any length); n: the shading normal, used to skip lights that
// cannot contribute (n.L <= 0) unless allLights.
void traceShadows(const Context& ctx, const glm::dvec3& P, const glm::vec3& ng, const glm::vec3& n, bool allLights,
                  uint8_t* visible, uint64_t& shadowRays) {
    const std::vector<core::Light>& lights = ctx.scene.lights;
    glm::vec3 pf(P);
    glm::vec3 ngUnit = glm::length(ng) > 0 ? glm::normalize(ng) : glm::vec3(0);
    RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    for (size_t i = 0; i < lights.size(); ++i) {
        const core::Light& light = lights[i];
        visible[i] = 0;
        if (light.type == core::LightType::Ambient) continue;
        glm::vec3 L;
        float factor = core::lightFactor(light, pf, L);
        if (!allLights && (factor == 0.0f || glm::dot(n, L) <= 0.0f)) continue; // contributes 0 anyway
        float tFar = std::numeric_limits<float>::infinity();
        if (light.type != core::LightType::Distant)
            tFar = float(glm::length(glm::dvec3(light.position) - P)) - ctx.shadowEpsilon;
        // Start off the surface on the light's side, so the ray does not find its own triangle.
        float side = glm::dot(ngUnit, L) >= 0.0f ? 1.0f : -1.0f;
        glm::vec3 o = pf + ngUnit * (side * ctx.shadowEpsilon);
        RTCRay ray;
        ray.org_x = o.x, ray.org_y = o.y, ray.org_z = o.z;
        ray.dir_x = L.x, ray.dir_y = L.y, ray.dir_z = L.z;
        ray.tnear = 0.0f;
        ray.tfar = tFar;
        ray.time = 0.0f;
        ray.mask = ~0u;
        ray.id = 0;
        ray.flags = 0;
        ++shadowRays;
        if (tFar > 0.0f) rtcOccluded1(ctx.embree.handle(), &ictx, &ray);
        visible[i] = ray.tfar >= 0.0f ? 1 : 0; // rtcOccluded1 sets tfar = -inf on a hit
    }
}

const core::Material& materialOf(const Context& ctx, const core::Object& obj, unsigned prim) {
    int m = obj.mesh.materials.size() > prim ? int(obj.mesh.materials[prim]) : obj.material;
    if (m < 0 || size_t(m) >= ctx.scene.materials.size()) return ctx.defaultMaterial;
    return ctx.scene.materials[size_t(m)];
}

// The texture's colour at a hit, with the uv derivatives per pixel that its filters need.
// uvOfPoint maps a point of the surface's tangent plane at P (normal n) to uv: affine for a
// triangle, the shape's parameterization (seams unwrapped to the side of P's uv) otherwise.
template <class UvOfPoint>
glm::vec4 textureAt(const Context& ctx, const core::Texture& tex, glm::vec2 uv, float px, float py,
                    const glm::dvec3& P, const glm::dvec3& n, UvOfPoint uvOfPoint) {
    // Non-mipmapped, isotropic and min = mag: the footprint changes nothing.
    if (tex.minFilter == tex.magFilter && !(tex.maxAnisotropy > 1.0f)) return core::sampleTexture(tex, uv);
    // Where the ray through continuous pixel position (qx, qy) meets the tangent plane.
    auto onPlane = [&](float qx, float qy, glm::dvec3& Q) {
        const core::Ray r = ctx.camera.ray(qx, qy);
        const glm::dvec3 ro(r.origin), rd(r.dir);
        const double den = glm::dot(rd, n);
        if (den == 0.0 || !std::isfinite(den)) return false;
        Q = ro + rd * (glm::dot(P - ro, n) / den);
        return true;
    };
    glm::vec2 dx(0), dy(0);
    if (ctx.options.lod == Lod::Quad) {
        // GL evaluates derivatives over 2x2 quads of pixel centres aligned on even window
        // coordinates (y up), every pixel of a quad sharing its first pixel's differences: the
        // quad's first pixel (even x, even window y), its x neighbour and its y neighbour.
        const int H = ctx.camera.height;
        const int ix = std::clamp(int(std::floor(px)), 0, ctx.camera.width - 1);
        const int wy = H - 1 - std::clamp(int(std::floor(py)), 0, H - 1); // window row, 0 at the bottom
        const float bx = float(ix & ~1) + 0.5f, by = float(H - 1 - (wy & ~1)) + 0.5f; // image position
        glm::dvec3 Q0, Qx, Qy;
        if (onPlane(bx, by, Q0) && onPlane(bx + 1.0f, by, Qx) && onPlane(bx, by - 1.0f, Qy)) {
            const glm::vec2 u0 = uvOfPoint(Q0);
            dx = uvOfPoint(Qx) - u0;
            dy = uvOfPoint(Qy) - u0;
        }
    } else {
        // Ray differentials (Igehy 1999) at the sample's own position: the pinhole camera's
        // direction scaled to unit depth, D = d / (d . f), is affine in the pixel position, so one
        // pixel's difference is its exact derivative; on the plane, dP = t (dD - (dD . n) / (D . n) D).
        // uv's derivative along dP by a central difference over 1/16 of it (exact for triangles).
        const core::Ray r = ctx.camera.ray(px, py), rx = ctx.camera.ray(px + 1.0f, py), ry = ctx.camera.ray(px, py - 1.0f);
        auto unitDepth = [&](const core::Ray& q) { return glm::dvec3(q.dir) / glm::dot(glm::dvec3(q.dir), ctx.forward); };
        const glm::dvec3 ro(r.origin), D = unitDepth(r);
        const double Dn = glm::dot(D, n);
        if (Dn != 0.0 && std::isfinite(Dn)) {
            const double t = glm::dot(P - ro, n) / Dn;
            auto dP = [&](const glm::dvec3& dD) { return t * (dD - (glm::dot(dD, n) / Dn) * D); };
            const double h = 1.0 / 16.0;
            auto derivative = [&](const glm::dvec3& d) {
                return (uvOfPoint(P + h * d) - uvOfPoint(P - h * d)) / float(2 * h);
            };
            dx = derivative(dP(unitDepth(rx) - D));
            dy = derivative(dP(unitDepth(ry) - D)); // window y up: image row up
        }
    }
    return core::sampleTextureGrad(tex, uv, dx, dy);
}

// Shades one hit. tEmbree: Embree's hit distance; (px, py): the continuous pixel position of the ray.
Sample shadeHit(const Context& ctx, const core::Ray& ray, float px, float py, unsigned geomID, unsigned primID,
                float u, float v, float tEmbree, uint64_t& shadowRays) {
    Sample out;
    out.hit = true;
    const GeometryInfo& g = ctx.embree.geometry(geomID);
    const core::Object& obj = ctx.scene.objects[size_t(g.object)];
    out.object = uint32_t(g.object) + 1;
    const core::ShadingMode mode = ctx.options.shading;
    const bool twoSided = ctx.scene.twoSided;
    glm::dvec3 o(ray.origin), d(ray.dir);
    uint8_t* visible = nullptr;
    if (ctx.options.shadows) {
        thread_local std::vector<uint8_t> visibleBuffer; // sized once per thread, not per pixel
        visibleBuffer.resize(ctx.scene.lights.size());
        visible = visibleBuffer.data();
    }

    if (g.analytic()) {
        // Exact mode on an analytic shape: the double-precision root nearest Embree's float t.
        AnalyticHit h;
        if (!intersectAnalytic(g, o, d, double(ray.tNear), double(ray.tFar) * (1 + 1e-6), h)) {
            h.t = double(tEmbree); // not expected: Embree's callback found this root
            h.pObject = glm::dvec3(g.objectFromWorld * glm::dvec4(o + h.t * d, 1.0)) - g.center;
            const glm::dvec3& q = h.pObject;
            h.nObject = q;
            if (g.kind == GeometryKind::Torus) h.nObject = torusNormal(g.majorRadius, q);
            if (g.kind == GeometryKind::Cylinder) {
                bool onCap = g.caps && std::abs(q.y) >= g.halfHeight * (1 - 1e-6) &&
                             q.x * q.x + q.z * q.z < g.radius * g.radius * (1 - 1e-6);
                h.part = int(!onCap ? CylinderPart::Side : q.y > 0 ? CylinderPart::Top : CylinderPart::Bottom);
                h.nObject = cylinderNormal(CylinderPart(h.part), q);
            }
        }
        glm::dvec3 P = o + h.t * d;
        glm::vec3 nTrue(worldNormal(g, h.nObject)); // world space, outward
        glm::vec3 V(glm::normalize(ctx.eye - P));
        glm::vec3 N = core::orientNormal(nTrue, nTrue, V, twoSided);
        const core::Material& mat = materialOf(ctx, obj, primID);
        // uv (atan2 and the like) feeds the texture and the uv layer only.
        glm::vec2 uv(0);
        if (mat.texture >= 0 || ctx.options.allLayers) uv = analyticUv(g, h.pObject, h.part);
        glm::vec3 T(1);
        if (mat.texture >= 0) {
            const core::Texture& tex = ctx.scene.textures[size_t(mat.texture)];
            // A tangent-plane point mapped back to the surface's parameterization (a periodic
            // coordinate unwrapped to the nearer side of its seam).
            const bool periodicT = g.kind == GeometryKind::Torus;
            const bool periodicS = periodicT || g.kind == GeometryKind::Sphere ||
                                   (g.kind == GeometryKind::Cylinder && h.part == int(CylinderPart::Side));
            auto unwrap = [](float w, float ref) {
                if (w - ref > 0.5f) return w - 1.0f;
                if (w - ref < -0.5f) return w + 1.0f;
                return w;
            };
            auto uvOfPoint = [&](const glm::dvec3& Q) {
                glm::dvec3 q = glm::dvec3(g.objectFromWorld * glm::dvec4(Q, 1.0)) - g.center;
                glm::vec2 w = analyticUv(g, q, h.part);
                if (periodicS) w.x = unwrap(w.x, uv.x);
                if (periodicT) w.y = unwrap(w.y, uv.y);
                return w;
            };
            T = glm::vec3(textureAt(ctx, tex, uv, px, py, P, glm::dvec3(nTrue), uvOfPoint));
        }
        core::SurfacePoint sp;
        sp.position = glm::vec3(P);
        sp.normal = N;
        sp.toEye = V;
        sp.ka = mat.ambient * T;
        sp.kd = mat.diffuse * T;
        sp.ks = mat.specular;
        sp.ke = mat.emission;
        sp.shininess = mat.shininess;
        if (visible) traceShadows(ctx, P, nTrue, N, false, visible, shadowRays);
        out.c = shadeLights(ctx, sp, visible);
        out.normal = N;
        if (ctx.options.allLayers) out.depth = float(glm::dot(P - ctx.eye, ctx.forward));
        out.uv = uv;
        return out;
    }

    // A triangle of the object's world-space mesh.
    const core::Mesh& m = obj.mesh;
    const glm::uvec3 tri = m.triangles[primID];
    glm::dvec3 p0(m.positions[tri.x]), p1(m.positions[tri.y]), p2(m.positions[tri.z]);
    // Barycentrics in double from the same ray (Embree's are float): GL interpolates varyings with
    // more care than float u, v allow, and uv/normal agreement with GL depends on it.
    double t, b1, b2;
    if (!planeHit(o, d, p0, p1, p2, t, b1, b2)) {
        t = double(tEmbree);
        b1 = double(u);
        b2 = double(v);
    }
    double b0 = 1.0 - b1 - b2;
    glm::dvec3 P = b0 * p0 + b1 * p1 + b2 * p2;
    glm::vec3 ng = m.faceNormals.size() > primID ? m.faceNormals[primID]
                                                  : glm::vec3(glm::cross(p1 - p0, p2 - p0)); // the spec's Ng
    glm::vec3 V(glm::normalize(ctx.eye - P));
    const bool back = twoSided && glm::dot(ng, V) < 0.0f;
    const core::Material& mat = materialOf(ctx, obj, primID);
    auto interpolateNormal = [&]() {
        if (m.normals.empty()) return glm::vec3(glm::normalize(glm::dvec3(ng)));
        glm::dvec3 n = b0 * glm::dvec3(m.normals[tri.x]) + b1 * glm::dvec3(m.normals[tri.y]) +
                       b2 * glm::dvec3(m.normals[tri.z]);
        return glm::vec3(glm::normalize(n));
    };
    auto uvAtBary = [&](double c1, double c2) {
        glm::dvec2 w = (1.0 - c1 - c2) * glm::dvec2(m.uvs[tri.x]) + c1 * glm::dvec2(m.uvs[tri.y]) +
                       c2 * glm::dvec2(m.uvs[tri.z]);
        return glm::vec2(w);
    };
    glm::vec2 uv(0);
    // uv feeds the texture and the uv layer; a colour-only render of an untextured material needs neither.
    if (!m.uvs.empty() && (mat.texture >= 0 || ctx.options.allLayers)) uv = uvAtBary(b1, b2);
    glm::vec3 T(1);
    if (mat.texture >= 0 && !m.uvs.empty()) {
        const core::Texture& tex = ctx.scene.textures[size_t(mat.texture)];
        // A point of the triangle's plane: its barycentrics from the edge Gram matrix, then uv.
        const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
        const double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
        const double det = a11 * a22 - a12 * a12;
        auto uvOfPoint = [&](const glm::dvec3& Q) {
            if (!(det > 0.0)) return uv; // a degenerate triangle: no footprint (magnification)
            const glm::dvec3 r = Q - p0;
            const double r1 = glm::dot(r, e1), r2 = glm::dot(r, e2);
            return uvAtBary((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det);
        };
        const glm::dvec3 nPlane = glm::cross(e1, e2);
        T = glm::vec3(textureAt(ctx, tex, uv, px, py, P, nPlane, uvOfPoint));
    }

    glm::vec3 N;
    if (mode == core::ShadingMode::Flat) {
        N = glm::normalize(ng);
    } else {
        N = interpolateNormal();
    }
    N = back ? -N : N; // the two-sided rule with the triangle's winding (core::orientNormal)

    if (mode == core::ShadingMode::Gouraud) {
        // The CPU twin of a GL Gouraud shader: the model at the three vertices (with the normal
        // flipped for a back-facing hit: the "back" result of two-sided lighting), interpolated.
        if (visible) traceShadows(ctx, P, ng, N, true, visible, shadowRays);
        core::Components vc[3];
        const unsigned idx[3] = {tri.x, tri.y, tri.z};
        for (int k = 0; k < 3; ++k) {
            glm::vec3 pk = m.positions[idx[k]];
            glm::vec3 nk = m.normals.empty() ? glm::normalize(ng) : m.normals[idx[k]];
            core::SurfacePoint sp;
            sp.position = pk;
            sp.normal = back ? -nk : nk;
            sp.toEye = glm::vec3(glm::normalize(ctx.eye - glm::dvec3(pk)));
            sp.ka = mat.ambient;
            sp.kd = mat.diffuse;
            sp.ks = mat.specular;
            sp.ke = mat.emission;
            sp.shininess = mat.shininess;
            vc[k] = shadeLights(ctx, sp, visible);
        }
        auto lerp3 = [&](const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
            return glm::vec3(b0 * glm::dvec3(a) + b1 * glm::dvec3(b) + b2 * glm::dvec3(c));
        };
        out.c.ambient = lerp3(vc[0].ambient, vc[1].ambient, vc[2].ambient) * T;
        out.c.diffuse = lerp3(vc[0].diffuse, vc[1].diffuse, vc[2].diffuse) * T;
        out.c.specular = lerp3(vc[0].specular, vc[1].specular, vc[2].specular);
        out.c.emission = lerp3(vc[0].emission, vc[1].emission, vc[2].emission);
    } else {
        core::SurfacePoint sp;
        sp.position = glm::vec3(P);
        sp.normal = N;
        sp.toEye = V;
        sp.ka = mat.ambient * T;
        sp.kd = mat.diffuse * T;
        sp.ks = mat.specular;
        sp.ke = mat.emission;
        sp.shininess = mat.shininess;
        if (visible) traceShadows(ctx, P, ng, N, false, visible, shadowRays);
        out.c = shadeLights(ctx, sp, visible);
    }
    out.normal = N;
    if (ctx.options.allLayers) out.depth = float(glm::dot(P - ctx.eye, ctx.forward));
    out.uv = uv;
    return out;
}

// Traces the 16 rays of block (bx, by) at sub-pixel offsets (RayTables::offset) si, sj as one
// coherent packet and shades every lane. Lanes outside the image are masked off.
void tracePacket(const Context& ctx, int bx, int by, int si, int sj, Sample (&samples)[16], uint64_t& rays,
                 uint64_t& shadowRays) {
    const int strata = int(std::lround(std::sqrt(double(ctx.options.spp))));
    const float ox = RayTables::offset(si, strata), oy = RayTables::offset(sj, strata);
    const glm::dvec3* columns = ctx.rays.column(si);
    const glm::dvec3* rowTerms = ctx.rays.row(sj);
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    core::Ray primary[16];
    float pxs[16], pys[16];
    const int w = ctx.scene.width, h = ctx.scene.height;
    for (int k = 0; k < 16; ++k) {
        int x = bx + k % kBlock, y = by + k / kBlock;
        valid[k] = (x < w && y < h) ? -1 : 0;
        pxs[k] = float(x) + ox;
        pys[k] = float(y) + oy;
        core::Ray r = valid[k] ? ctx.camera.fromTerms(columns[x], rowTerms[y]) : core::Ray{};
        primary[k] = r;
        rh.ray.org_x[k] = r.origin.x;
        rh.ray.org_y[k] = r.origin.y;
        rh.ray.org_z[k] = r.origin.z;
        rh.ray.dir_x[k] = r.dir.x;
        rh.ray.dir_y[k] = r.dir.y;
        rh.ray.dir_z[k] = r.dir.z;
        rh.ray.tnear[k] = r.tNear;
        rh.ray.tfar[k] = r.tFar;
        rh.ray.time[k] = 0.0f;
        rh.ray.mask[k] = ~0u;
        rh.ray.id[k] = unsigned(k);
        rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        if (valid[k]) ++rays;
    }
    RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    ictx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT; // primary rays of a 4x4 block are coherent
    rtcIntersect16(valid, ctx.embree.handle(), &ictx, &rh);
    for (int k = 0; k < 16; ++k) {
        if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
            samples[k] = Sample{};
            continue;
        }
        samples[k] = shadeHit(ctx, primary[k], pxs[k], pys[k], rh.hit.geomID[k], rh.hit.primID[k], rh.hit.u[k],
                              rh.hit.v[k], rh.ray.tfar[k], shadowRays);
    }
}

void renderBlock(const Context& ctx, core::Frame& frame, int bx, int by, uint64_t& rays, uint64_t& shadowRays) {
    const int strata = int(std::lround(std::sqrt(double(ctx.options.spp))));
    const bool all = ctx.options.allLayers;
    const glm::vec3 bg = ctx.scene.background;
    const int w = ctx.scene.width, h = ctx.scene.height;
    Sample samples[16];
    if (strata == 1) {
        // One sample per pixel: written straight from the packet (the sums below with one term and
        // inv = 1 give exactly these values); only the colour unless every layer is wanted.
        tracePacket(ctx, bx, by, 0, 0, samples, rays, shadowRays);
        for (int k = 0; k < 16; ++k) {
            int x = bx + k % kBlock, y = by + k / kBlock;
            if (x >= w || y >= h) continue;
            size_t i = size_t(y) * size_t(w) + size_t(x);
            const Sample& s = samples[k];
            frame.color[i] = s.hit ? glm::vec4(s.c.total(), 1.0f) : glm::vec4(bg, 0.0f);
            if (!all) continue;
            frame.ambient[i] = s.c.ambient;
            frame.diffuse[i] = s.c.diffuse;
            frame.specular[i] = s.c.specular;
            frame.emission[i] = s.c.emission;
            frame.normal[i] = s.normal;
            frame.depth[i] = s.depth;
            frame.object[i] = s.object;
            frame.uv[i] = s.uv;
        }
        return;
    }
    Sample centre[16];
    glm::vec3 color[16], ambient[16], diffuse[16], specular[16], emission[16];
    float coverage[16];
    for (int k = 0; k < 16; ++k) {
        color[k] = ambient[k] = diffuse[k] = specular[k] = emission[k] = glm::vec3(0);
        coverage[k] = 0;
    }
    bool haveCentre = false;
    for (int sj = 0; sj < strata; ++sj) {
        for (int si = 0; si < strata; ++si) {
            tracePacket(ctx, bx, by, si, sj, samples, rays, shadowRays);
            for (int k = 0; k < 16; ++k) {
                const Sample& s = samples[k];
                if (s.hit) {
                    color[k] += s.c.total();
                    ambient[k] += s.c.ambient;
                    diffuse[k] += s.c.diffuse;
                    specular[k] += s.c.specular;
                    emission[k] += s.c.emission;
                    coverage[k] += 1.0f;
                } else {
                    color[k] += bg;
                }
            }
            if (strata % 2 == 1 && si == strata / 2 && sj == strata / 2) {
                std::copy(std::begin(samples), std::end(samples), std::begin(centre));
                haveCentre = true;
            }
        }
    }
    // The object, depth, normal and uv layers keep the pixel-centre sample (an even grid has none
    // among its strata: one more packet through the centres).
    if (all && !haveCentre) tracePacket(ctx, bx, by, strata, strata, centre, rays, shadowRays);
    const float inv = 1.0f / float(strata * strata);
    for (int k = 0; k < 16; ++k) {
        int x = bx + k % kBlock, y = by + k / kBlock;
        if (x >= w || y >= h) continue;
        size_t i = size_t(y) * size_t(w) + size_t(x);
        frame.color[i] = glm::vec4(color[k] * inv, coverage[k] * inv);
        if (!all) continue;
        frame.ambient[i] = ambient[k] * inv;
        frame.diffuse[i] = diffuse[k] * inv;
        frame.specular[i] = specular[k] * inv;
        frame.emission[i] = emission[k] * inv;
        const Sample& c = centre[k];
        frame.normal[i] = c.normal;
        frame.depth[i] = c.depth;
        frame.object[i] = c.object;
        frame.uv[i] = c.uv;
    }
}

} // namespace

core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats) {
    core::checkSpp(options.spp);
    core::checkImageSize(scene.width, scene.height);
    if (options.threads < 0) core::fail("--threads " + std::to_string(options.threads) + ": must be >= 0");

    // Limits TBB (our tiles and Embree's BVH build) to the requested number of threads.
    std::optional<tbb::global_control> limit;
    if (options.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));

    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    const bool analytic = options.shading == core::ShadingMode::Exact;
    EmbreeScene embree(scene, analytic, options.threads);
    auto t1 = Clock::now();

    const PixelCamera camera(scene.camera, scene.width, scene.height);
    Context ctx{scene, options, embree, camera, RayTables(camera, int(std::lround(std::sqrt(double(options.spp))))),
                glm::dvec3(scene.camera.eye),
                glm::dvec3(scene.camera.forward()), core::Material{}, 1e-4f};
    RTCBounds b;
    rtcGetSceneBounds(embree.handle(), &b);
    if (b.upper_x >= b.lower_x) {
        glm::vec3 ext(b.upper_x - b.lower_x, b.upper_y - b.lower_y, b.upper_z - b.lower_z);
        glm::vec3 far(std::max(std::abs(b.lower_x), std::abs(b.upper_x)), std::max(std::abs(b.lower_y), std::abs(b.upper_y)),
                      std::max(std::abs(b.lower_z), std::abs(b.upper_z)));
        // Large enough to step over float rounding of the hit point, small against the scene.
        ctx.shadowEpsilon = std::max(1e-5f * glm::length(ext), 1e-6f * glm::length(far)) + 1e-7f;
    }

    core::Frame frame;
    if (options.allLayers) {
        frame.resize(scene.width, scene.height, scene.background);
    } else {
        frame.width = scene.width;
        frame.height = scene.height;
        frame.color.assign(frame.pixelCount(), glm::vec4(scene.background, 0.0f));
    }

    const int tilePixels = kBlock * kTileBlocks;
    const int tilesX = (scene.width + tilePixels - 1) / tilePixels;
    const int tilesY = (scene.height + tilePixels - 1) / tilePixels;
    std::unique_ptr<core::Progress> progress;
    if (options.progress) progress = std::make_unique<core::Progress>("ray", size_t(tilesX) * size_t(tilesY));
    std::atomic<uint64_t> rays{0}, shadowRays{0};
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY), [&](const tbb::blocked_range<int>& range) {
        uint64_t localRays = 0, localShadow = 0;
        for (int tile = range.begin(); tile != range.end(); ++tile) {
            if (options.cancel && options.cancel->load(std::memory_order_relaxed)) break;
            int tx = (tile % tilesX) * tilePixels, ty = (tile / tilesX) * tilePixels;
            for (int by = ty; by < std::min(ty + tilePixels, scene.height); by += kBlock)
                for (int bx = tx; bx < std::min(tx + tilePixels, scene.width); bx += kBlock)
                    renderBlock(ctx, frame, bx, by, localRays, localShadow);
            if (progress) progress->advance();
        }
        rays += localRays + localShadow;
        shadowRays += localShadow;
    });
    if (options.cancel && options.cancel->load()) core::fail("ray: cancelled");
    if (progress) progress->finish();
    embree.checkErrors();
    auto t2 = Clock::now();
    if (stats) {
        stats->buildSeconds = std::chrono::duration<double>(t1 - t0).count();
        stats->renderSeconds = std::chrono::duration<double>(t2 - t1).count();
        stats->rays = rays.load();
        stats->shadowRays = shadowRays.load();
    }
    return frame;
}

} // namespace rt
