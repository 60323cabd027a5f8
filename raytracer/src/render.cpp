// The ray caster's integrator: coherent 16-wide primary packets over 4x4 pixel blocks in TBB
// tiles, then the shading mode asked for at every hit (docs/shading-model.md): the common hits
// (untextured triangles and analytic shapes at phong, flat and exact) shaded as one float packet
// (rt/packet_shade.h), Gouraud and textured hits one by one.
#include "rt/render.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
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
#include "rt/packet_hits.h"
#include "rt/packet_shade.h"
#include "rt/ray_tables.h"

namespace rt {

namespace {

constexpr int kBlock = 4;      // a 4x4 pixel block is one 16-wide packet
constexpr int kTileBlocks = 4; // a tile is 4x4 blocks (16x16 pixels), the unit of TBB work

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
    // Normalized in double: a float |ng|^2 overflows for faces of a scene near 1e11 (ng ~ 1e20).
    const glm::dvec3 ngd(ng);
    glm::vec3 ngUnit = glm::length(ngd) > 0 ? glm::vec3(glm::normalize(ngd)) : glm::vec3(0);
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

// The index into Scene::materials of triangle `prim`'s material (the object's without per-triangle
// ones); materialOf resolves it.
int64_t materialIndex(const core::Object& obj, unsigned prim) {
    return obj.mesh.materials.size() > prim ? int64_t(obj.mesh.materials[prim]) : int64_t(obj.material);
}

const core::Material& materialOf(const Context& ctx, const core::Object& obj, unsigned prim) {
    const int64_t m = materialIndex(obj, prim);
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

// The material at P with the texture colour T applied to ka and kd (the spec's ka', kd').
core::SurfacePoint surfacePoint(const core::Material& mat, const glm::vec3& P, const glm::vec3& N, const glm::vec3& V,
                                const glm::vec3& T) {
    core::SurfacePoint sp;
    sp.position = P;
    sp.normal = N;
    sp.toEye = V;
    sp.ka = mat.ambient * T;
    sp.kd = mat.diffuse * T;
    sp.ks = mat.specular;
    sp.ke = mat.emission;
    sp.shininess = mat.shininess;
    return sp;
}

// The per-pixel model at one surface point, with its shadow rays when asked for.
core::Components shadePoint(const Context& ctx, const core::SurfacePoint& sp, const glm::dvec3& P, const glm::vec3& ng,
                            uint64_t& shadowRays) {
    uint8_t* visible = nullptr;
    if (ctx.options.shadows) {
        thread_local std::vector<uint8_t> visibleBuffer; // sized once per thread, not per pixel
        visibleBuffer.resize(ctx.scene.lights.size());
        visible = visibleBuffer.data();
        traceShadows(ctx, P, ng, sp.normal, false, visible, shadowRays);
    }
    return shadeLights(ctx, sp, visible);
}

// The texture colour of an analytic shape's hit: its footprint maps tangent-plane points back to
// the shape's parameterization (a periodic coordinate unwrapped to the nearer side of its seam).
glm::vec3 analyticTexture(const Context& ctx, const GeometryInfo& g, const AnalyticHit& h, const core::Texture& tex,
                          glm::vec2 uv, float px, float py, const glm::dvec3& P, const glm::vec3& nTrue) {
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
    return glm::vec3(textureAt(ctx, tex, uv, px, py, P, glm::dvec3(nTrue), uvOfPoint));
}

// Exact mode on an analytic shape (one hit).
Sample shadeAnalytic(const Context& ctx, const GeometryInfo& g, const core::Object& obj, const core::Ray& ray,
                     float px, float py, unsigned primID, float tEmbree, float u, float v, uint64_t& shadowRays) {
    const glm::dvec3 o(ray.origin), d(ray.dir);
    const AnalyticHit h = analyticHitAt(g, o, d, storedRoot(tEmbree, u), storedPart(v));
    const glm::dvec3 P = o + h.t * d;
    const glm::vec3 nTrue(worldNormal(g, h.nObject)); // world space, outward
    const glm::vec3 V(glm::normalize(ctx.eye - P));
    const glm::vec3 N = core::orientNormal(nTrue, nTrue, V, ctx.scene.twoSided);
    const core::Material& mat = materialOf(ctx, obj, primID);
    Sample out;
    // uv (atan2 and the like) feeds the texture and the uv layer only.
    if (mat.texture >= 0 || ctx.options.allLayers) out.uv = analyticUv(g, h.pObject, h.part);
    glm::vec3 T(1);
    if (mat.texture >= 0)
        T = analyticTexture(ctx, g, h, ctx.scene.textures[size_t(mat.texture)], out.uv, px, py, P, nTrue);
    out.c = shadePoint(ctx, surfacePoint(mat, glm::vec3(P), N, V, T), P, nTrue, shadowRays);
    out.normal = N;
    out.depth = float(glm::dot(P - ctx.eye, ctx.forward));
    return out;
}

// The CPU twin of a GL Gouraud shader: the model at the three vertices of the triangle (with the
// normal flipped for a back-facing hit: the "back" result of two-sided lighting), interpolated.
core::Components shadeGouraud(const Context& ctx, const core::Mesh& m, const glm::uvec3& tri, const glm::dvec3& b,
                              const core::Material& mat, bool back, const glm::vec3& T, const glm::dvec3& P,
                              const glm::vec3& ng, const glm::vec3& N, uint64_t& shadowRays) {
    uint8_t* visible = nullptr;
    if (ctx.options.shadows) {
        thread_local std::vector<uint8_t> visibleBuffer;
        visibleBuffer.resize(ctx.scene.lights.size());
        visible = visibleBuffer.data();
        traceShadows(ctx, P, ng, N, true, visible, shadowRays);
    }
    core::Components vc[3];
    const unsigned idx[3] = {tri.x, tri.y, tri.z};
    for (int k = 0; k < 3; ++k) {
        const glm::vec3 pk = m.positions[idx[k]];
        const glm::vec3 nk = m.normals.empty() ? glm::normalize(ng) : m.normals[idx[k]];
        const glm::vec3 vk(glm::normalize(ctx.eye - glm::dvec3(pk)));
        vc[k] = shadeLights(ctx, surfacePoint(mat, pk, back ? -nk : nk, vk, glm::vec3(1)), visible);
    }
    auto lerp3 = [&](const glm::vec3& a, const glm::vec3& bb, const glm::vec3& c) {
        return glm::vec3(b.x * glm::dvec3(a) + b.y * glm::dvec3(bb) + b.z * glm::dvec3(c));
    };
    core::Components out;
    out.ambient = lerp3(vc[0].ambient, vc[1].ambient, vc[2].ambient) * T;
    out.diffuse = lerp3(vc[0].diffuse, vc[1].diffuse, vc[2].diffuse) * T;
    out.specular = lerp3(vc[0].specular, vc[1].specular, vc[2].specular);
    out.emission = lerp3(vc[0].emission, vc[1].emission, vc[2].emission);
    return out;
}

// A triangle of the object's world-space mesh, one hit: every mode, textures included. Barycentrics
// in double from the same ray (Embree's are float), for the texture footprint and Gouraud's sums.
Sample shadeTriangle(const Context& ctx, const core::Object& obj, const core::Ray& ray, float px, float py,
                     unsigned primID, float u, float v, float tEmbree, uint64_t& shadowRays) {
    const glm::dvec3 o(ray.origin), d(ray.dir);
    const core::Mesh& m = obj.mesh;
    const glm::uvec3 tri = m.triangles[primID];
    const glm::dvec3 p0(m.positions[tri.x]), p1(m.positions[tri.y]), p2(m.positions[tri.z]);
    double t, b1, b2;
    if (!planeHit(o, d, p0, p1, p2, t, b1, b2)) {
        t = double(tEmbree);
        b1 = double(u);
        b2 = double(v);
    }
    const double b0 = 1.0 - b1 - b2;
    const glm::dvec3 P = b0 * p0 + b1 * p1 + b2 * p2;
    const glm::vec3 ng = m.faceNormals.size() > primID ? m.faceNormals[primID]
                                                        : glm::vec3(glm::cross(p1 - p0, p2 - p0)); // the spec's Ng
    const glm::vec3 V(glm::normalize(ctx.eye - P));
    const bool back = ctx.scene.twoSided && glm::dot(ng, V) < 0.0f;
    const core::Material& mat = materialOf(ctx, obj, primID);
    auto uvAtBary = [&](double c1, double c2) {
        glm::dvec2 w = (1.0 - c1 - c2) * glm::dvec2(m.uvs[tri.x]) + c1 * glm::dvec2(m.uvs[tri.y]) +
                       c2 * glm::dvec2(m.uvs[tri.z]);
        return glm::vec2(w);
    };
    Sample out;
    // uv feeds the texture and the uv layer; a colour-only render of an untextured material needs neither.
    if (!m.uvs.empty() && (mat.texture >= 0 || ctx.options.allLayers)) out.uv = uvAtBary(b1, b2);
    glm::vec3 T(1);
    if (mat.texture >= 0 && !m.uvs.empty()) {
        // A point of the triangle's plane: its barycentrics from the edge Gram matrix, then uv.
        const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
        const double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
        const double det = a11 * a22 - a12 * a12;
        const glm::vec2 uv = out.uv;
        auto uvOfPoint = [&](const glm::dvec3& Q) {
            if (!(det > 0.0)) return uv; // a degenerate triangle: no footprint (magnification)
            const glm::dvec3 r = Q - p0;
            const double r1 = glm::dot(r, e1), r2 = glm::dot(r, e2);
            return uvAtBary((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det);
        };
        const core::Texture& tex = ctx.scene.textures[size_t(mat.texture)];
        T = glm::vec3(textureAt(ctx, tex, uv, px, py, P, glm::cross(e1, e2), uvOfPoint));
    }
    glm::vec3 N;
    if (ctx.options.shading == core::ShadingMode::Flat || m.normals.empty()) {
        N = glm::vec3(glm::normalize(glm::dvec3(ng)));
    } else {
        N = glm::vec3(glm::normalize(b0 * glm::dvec3(m.normals[tri.x]) + b1 * glm::dvec3(m.normals[tri.y]) +
                                     b2 * glm::dvec3(m.normals[tri.z])));
    }
    N = back ? -N : N; // the two-sided rule with the triangle's winding (core::orientNormal)
    if (ctx.options.shading == core::ShadingMode::Gouraud)
        out.c = shadeGouraud(ctx, m, tri, {b0, b1, b2}, mat, back, T, P, ng, N, shadowRays);
    else
        out.c = shadePoint(ctx, surfacePoint(mat, glm::vec3(P), N, V, T), P, ng, shadowRays);
    out.normal = N;
    out.depth = float(glm::dot(P - ctx.eye, ctx.forward));
    return out;
}

// Shades one hit. tEmbree, u, v: Embree's hit distance and barycentrics (an analytic shape's stored
// root, rt::storedRoot); (px, py): the continuous pixel position of the ray.
Sample shadeHit(const Context& ctx, const core::Ray& ray, float px, float py, unsigned geomID, unsigned primID,
                float u, float v, float tEmbree, uint64_t& shadowRays) {
    const GeometryInfo& g = ctx.embree.geometry(geomID);
    const core::Object& obj = ctx.scene.objects[size_t(g.object)];
    Sample out = g.analytic() ? shadeAnalytic(ctx, g, obj, ray, px, py, primID, tEmbree, u, v, shadowRays)
                              : shadeTriangle(ctx, obj, ray, px, py, primID, u, v, tEmbree, shadowRays);
    out.hit = true;
    out.object = uint32_t(g.object) + 1;
    return out;
}

// A packet's shaded lanes, structure of arrays (Sample's fields over 16 lanes).
struct PacketSamples {
    PacketComponents c;
    Lanes3 normal;
    alignas(64) float depth[kLanes];
    alignas(64) float u[kLanes], v[kLanes];
    alignas(64) uint32_t object[kLanes];
    alignas(64) int32_t hit[kLanes];

    void set(int k, const Sample& s) {
        c.ambient.set(k, s.c.ambient);
        c.diffuse.set(k, s.c.diffuse);
        c.specular.set(k, s.c.specular);
        c.emission.set(k, s.c.emission);
        normal.set(k, s.normal);
        depth[k] = s.depth;
        u[k] = s.uv.x;
        v[k] = s.uv.y;
        object[k] = s.object;
        hit[k] = s.hit ? -1 : 0;
    }
    glm::vec3 total(int k) const { // core::Components::total, in its order
        return c.emission.get(k) + c.ambient.get(k) + c.diffuse.get(k) + c.specular.get(k);
    }
};

// Whether a hit goes through the packet path: the per-pixel modes on an untextured surface
// (Gouraud and textures are shaded one by one).
bool packetShaded(const Context& ctx, const core::Material& mat) {
    return ctx.options.shading != core::ShadingMode::Gouraud && mat.texture < 0;
}

// The shadow packet every light's set-up starts from: at each lane a harmless ray that ends before
// it starts (tfar -inf, no geometry in its mask), tnear 0, time 0, id k. A lit lane then sets its
// origin, direction, tfar and mask. Embree's AVX2 build reads the lanes that `valid` leaves out too
// (its rtcOccluded16 asserted on what they held as stack garbage: a NaN direction, a negative tnear).
const RTCRay16 kInertShadowRays = [] {
    RTCRay16 r;
    for (int k = 0; k < kLanes; ++k) {
        r.org_x[k] = r.org_y[k] = r.org_z[k] = 0.0f;
        r.dir_x[k] = r.dir_y[k] = 0.0f;
        r.dir_z[k] = 1.0f;
        r.tnear[k] = 0.0f;
        r.tfar[k] = -std::numeric_limits<float>::infinity();
        r.time[k] = 0.0f;
        r.mask[k] = 0u;
        r.id[k] = unsigned(k);
        r.flags[k] = 0u;
    }
    return r;
}();

// Shadow rays for the packet's lanes in `lanes`, one rtcOccluded16 per non-ambient light:
// visible[i * kLanes + k] as traceShadows (lanes a light cannot reach stay 0 without a ray).
void tracePacketShadows(const Context& ctx, const PacketPoints& p, const Lanes3& ngUnit, const int32_t* lanes,
                        int32_t* visible, uint64_t& shadowRays) {
    const std::vector<core::Light>& lights = ctx.scene.lights;
    RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    const float eps = ctx.shadowEpsilon;
    for (size_t i = 0; i < lights.size(); ++i) {
        int32_t* seen = visible + i * kLanes;
        std::fill(seen, seen + kLanes, 0);
        if (lights[i].type == core::LightType::Ambient) continue;
        Lanes3 L;
        alignas(64) float factor[kLanes], dist[kLanes];
        lightPacket(lights[i], p.position, L, factor, dist);
        alignas(64) RTCRay16 ray = kInertShadowRays;
        alignas(64) int valid[kLanes];
        bool any = false;
        for (int k = 0; k < kLanes; ++k) {
            const glm::vec3 l = L.get(k), n = p.normal.get(k), ng = ngUnit.get(k);
            valid[k] = 0;
            if (!lanes[k] || factor[k] == 0.0f || glm::dot(n, l) <= 0.0f) continue; // contributes 0 anyway
            ++shadowRays;
            const float tFar = lights[i].type == core::LightType::Distant ? dist[k] : dist[k] - eps;
            if (!(tFar > 0.0f)) {
                seen[k] = tFar >= 0.0f ? -1 : 0;
                continue;
            }
            // Start off the surface on the light's side, so the ray does not find its own triangle.
            const glm::vec3 o = p.position.get(k) + ng * (glm::dot(ng, l) >= 0.0f ? eps : -eps);
            ray.org_x[k] = o.x, ray.org_y[k] = o.y, ray.org_z[k] = o.z;
            ray.dir_x[k] = l.x, ray.dir_y[k] = l.y, ray.dir_z[k] = l.z;
            ray.tfar[k] = tFar;
            ray.mask[k] = ~0u;
            valid[k] = -1;
            any = true;
        }
        if (!any) continue;
        rtcOccluded16(valid, ctx.embree.handle(), &ictx, &ray);
        for (int k = 0; k < kLanes; ++k)
            if (valid[k]) seen[k] = ray.tfar[k] >= 0.0f ? -1 : 0; // rtcOccluded16 sets tfar = -inf on a hit
    }
}

// What shadePacket takes as `visible` for the lanes in `lanes`: their shadow rays
// (tracePacketShadows, into a buffer of the thread's) with --shadows, else nullptr.
const int32_t* packetVisibility(const Context& ctx, const PacketPoints& p, const Lanes3& ngUnit, const int32_t* lanes,
                                uint64_t& shadowRays) {
    if (!ctx.options.shadows) return nullptr;
    thread_local std::vector<int32_t> visibleRows; // sized once per thread, not per packet
    visibleRows.resize(ctx.scene.lights.size() * kLanes);
    tracePacketShadows(ctx, p, ngUnit, lanes, visibleRows.data(), shadowRays);
    return visibleRows.data();
}

// What rt::meshSurface needs of the render besides the hits.
MeshHitSettings meshHitSettings(const Context& ctx) {
    MeshHitSettings settings;
    settings.eye = ctx.rays.eye;
    settings.forward = glm::vec3(ctx.forward);
    settings.smooth = ctx.options.shading != core::ShadingMode::Flat;
    settings.twoSided = ctx.scene.twoSided;
    settings.uv = ctx.options.allLayers;
    settings.faceNormal = ctx.options.shadows; // the two-sided flip is meshSurface's own
    return settings;
}

// Embree's barycentrics (b1, b2) of a hit of triangle `prim` of `m` by the ray from `eye` along `d`.
// Its watertight intersector returns u = v = 0 (a hit at p0) when its barycentric denominator, an
// area in world units squared, is below 1e-18: tiny triangles (scenes near 1e-8) and grazing hits.
// Such a hit (or a true hit at p0) takes the double barycentrics of the one-by-one path.
void meshBarycentrics(const core::Mesh& m, unsigned prim, const glm::vec3& eye, const glm::vec3& d, float& b1,
                      float& b2) {
    if (b1 != 0.0f || b2 != 0.0f) return;
    const glm::uvec3 tri = m.triangles[prim];
    double t, c1, c2;
    if (planeHit(glm::dvec3(eye), glm::dvec3(d), glm::dvec3(m.positions[tri.x]), glm::dvec3(m.positions[tri.y]),
                 glm::dvec3(m.positions[tri.z]), t, c1, c2)) {
        b1 = float(c1);
        b2 = float(c2);
    }
}

// The common packet, every hit lane (hit[k] != 0) on one untextured mesh `obj` with one material,
// shaded as a whole: its material read once for every lane (shadePacket's `uniform`), no per-lane
// look-up, no lane kept from another path,
// nothing zeroed first (the lanes without a hit compute triangle 0 at p0 and are masked off).
// Gives the lanes what the general path of tracePacket gives them, bit for bit. False (nothing
// written) where the packet is not that case.
bool shadeMeshPacket(const Context& ctx, const GeometryInfo& g, const core::Object& obj, const RTCRayHit16& rh,
                     const int32_t* hit, PacketSamples& out, uint64_t& shadowRays) {
    const core::Mesh& m = obj.mesh;
    int first = 0;
    while (!hit[first]) ++first;
    const int64_t material = materialIndex(obj, rh.hit.primID[first]);
    if (!g.oneMaterial)
        for (int k = first + 1; k < kLanes; ++k)
            if (hit[k] && materialIndex(obj, rh.hit.primID[k]) != material) return false;
    const core::Material& mat = materialOf(ctx, obj, rh.hit.primID[first]);
    if (!packetShaded(ctx, mat)) return false;
    alignas(64) uint32_t prim[kLanes];
    alignas(64) float b1[kLanes], b2[kLanes];
    const glm::vec3 eye = ctx.rays.eye;
    if (wholePacketHits(hit, rh.hit, prim, b1, b2)) // some hit lane at u = v = 0, which meshBarycentrics checks
        for (int k = 0; k < kLanes; ++k)
            if (hit[k])
                meshBarycentrics(m, prim[k], eye, glm::vec3(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]), b1[k],
                                 b2[k]);
    PacketSurface surf;
    meshSurface(m, meshHitSettings(ctx), nullptr, prim, b1, b2, surf);
    PacketPoints p;
    p.position = surf.position;
    p.normal = surf.normal;
    p.toEye = surf.toEye;
    const int32_t* visible = packetVisibility(ctx, p, surf.faceNormal, hit, shadowRays);
    shadePacket(ctx.scene.lights, ctx.scene.specularModel, p, visible, out.c, &mat);
    std::memcpy(out.hit, hit, sizeof out.hit);
    if (!ctx.options.allLayers) return true; // renderBlock reads the colour through the hit mask
    static_assert(sizeof(PacketComponents) == 12 * sizeof(float) * kLanes);
    maskLanes(hit, out.c.ambient.x, out.c.ambient.x, 12); // zeros for the layers of lanes without a hit
    maskLanes(hit, surf.normal.x, out.normal.x, 3);
    maskLanes(hit, surf.depth, out.depth, 1);
    maskLanes(hit, surf.u, out.u, 1);
    maskLanes(hit, surf.v, out.v, 1);
    for (int k = 0; k < kLanes; ++k) out.object[k] = hit[k] ? uint32_t(g.object) + 1 : 0;
    return true;
}

// Traces the 16 rays of block (bx, by) at sub-pixel offsets (RayTables::offset) si, sj as one
// coherent packet and shades every lane. Lanes outside the image are masked off.
void tracePacket(const Context& ctx, int bx, int by, int si, int sj, PacketSamples& out, uint64_t& rays,
                 uint64_t& shadowRays) {
    const float ox = RayTables::offset(si, ctx.rays.strata), oy = RayTables::offset(sj, ctx.rays.strata);
    const glm::vec3 eye = ctx.rays.eye;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int32_t valid[kLanes];
    rays += uint64_t(packetRays(ctx.rays, bx, by, si, sj, rh, valid));
    alignas(64) float tFar[kLanes]; // before the trace shortens it to the hit
    std::memcpy(tFar, rh.ray.tfar, sizeof tFar);
    RTCIntersectContext ictx;
    rtcInitIntersectContext(&ictx);
    ictx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT; // primary rays of a 4x4 block are coherent
    rtcIntersect16(valid, ctx.embree.handle(), &ictx, &rh);

    alignas(64) int32_t hit[kLanes];
    unsigned geometry; // the one every hit lane hit, if any
    if (hitLanes(valid, rh.hit, hit, geometry) == 0) {
        // What renderBlock reads of lanes without a hit: no hit, and zeros for the layers.
        if (ctx.options.allLayers) out = PacketSamples{};
        else std::memset(out.hit, 0, sizeof out.hit);
        return;
    }
    if (geometry != RTC_INVALID_GEOMETRY_ID) {
        const GeometryInfo& g = ctx.embree.geometry(geometry);
        if (g.kind == GeometryKind::Mesh &&
            shadeMeshPacket(ctx, g, ctx.scene.objects[size_t(g.object)], rh, hit, out, shadowRays))
            return;
    }

    // Which lanes go through the packet: analytic shapes reconstructed here (the stored double root),
    // triangle hits by rt::meshSurface below; the others shaded one by one.
    out = PacketSamples{}; // every lane: no hit
    PacketPoints p{};      // lanes not shaded hold zeros
    PacketSurface surf{};
    alignas(64) int32_t packet[kLanes] = {}, onMesh[kLanes] = {};
    alignas(64) float b1[kLanes], b2[kLanes];
    int packetLanes = 0;
    const bool twoSided = ctx.scene.twoSided;
    // The geometry and the material of the lane before (most lanes of a packet hit the same ones),
    // looked up again only when they change.
    unsigned lastGeom = RTC_INVALID_GEOMETRY_ID;
    const GeometryInfo* g = nullptr;
    const core::Object* obj = nullptr;
    int64_t lastMaterial = -2; // no index materialIndex gives
    const core::Material* mat = nullptr;
    bool inPacket = false;
    for (int k = 0; k < kLanes; ++k) {
        const unsigned geomID = rh.hit.geomID[k];
        if (!valid[k] || geomID == RTC_INVALID_GEOMETRY_ID) continue;
        if (geomID != lastGeom) {
            lastGeom = geomID;
            g = &ctx.embree.geometry(geomID);
            obj = &ctx.scene.objects[size_t(g->object)];
            lastMaterial = -2;
        }
        const unsigned prim = rh.hit.primID[k];
        if (const int64_t m = materialIndex(*obj, prim); m != lastMaterial) {
            lastMaterial = m;
            mat = &materialOf(ctx, *obj, prim);
            inPacket = packetShaded(ctx, *mat);
        }
        const glm::vec3 d(rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]);
        auto laneRay = [&] { // the one-by-one paths' form of the lane's ray (not needed for triangles)
            core::Ray ray;
            ray.origin = eye;
            ray.dir = d;
            ray.tNear = rh.ray.tnear[k];
            ray.tFar = tFar[k];
            return ray;
        };
        if (!inPacket) {
            out.set(k, shadeHit(ctx, laneRay(), float(bx + k % kBlock) + ox, float(by + k / kBlock) + oy, geomID, prim,
                                rh.hit.u[k], rh.hit.v[k], rh.ray.tfar[k], shadowRays));
            continue;
        }
        packet[k] = -1;
        ++packetLanes;
        if (g->analytic()) {
            const glm::dvec3 o(eye), dd(d);
            const AnalyticHit hit =
                analyticHitAt(*g, o, dd, storedRoot(rh.ray.tfar[k], rh.hit.u[k]), storedPart(rh.hit.v[k]));
            // The point in double for V and the depth, as one by one: its float rounding, up to
            // 6e-8 of the distance from the world origin, would otherwise reach both.
            const glm::dvec3 Pd = o + hit.t * dd;
            const glm::vec3 P(Pd), ng(worldNormal(*g, hit.nObject));
            const glm::vec3 V(glm::normalize(o - Pd));
            glm::vec2 uv(0);
            if (ctx.options.allLayers) uv = analyticUv(*g, hit.pObject, hit.part);
            surf.position.set(k, P);
            surf.normal.set(k, core::orientNormal(ng, ng, V, twoSided));
            surf.toEye.set(k, V);
            surf.faceNormal.set(k, ng);
            surf.depth[k] = float(glm::dot(Pd - o, ctx.forward));
            surf.u[k] = uv.x;
            surf.v[k] = uv.y;
        } else {
            onMesh[k] = -1;
            b1[k] = rh.hit.u[k];
            b2[k] = rh.hit.v[k];
            meshBarycentrics(obj->mesh, prim, eye, d, b1[k], b2[k]);
        }
        p.ka.set(k, mat->ambient);
        p.kd.set(k, mat->diffuse);
        p.ks.set(k, mat->specular);
        p.ke.set(k, mat->emission);
        p.shininess[k] = mat->shininess;
        out.object[k] = uint32_t(g->object) + 1;
        out.hit[k] = -1;
    }
    if (packetLanes == 0) return;
    // The triangle hits, one call per mesh among them (a packet mostly meets one).
    const MeshHitSettings settings = meshHitSettings(ctx);
    for (int k = 0; k < kLanes; ++k) {
        if (!onMesh[k]) continue;
        const unsigned geomID = rh.hit.geomID[k];
        alignas(64) int32_t lanes[kLanes];
        for (int j = 0; j < kLanes; ++j) {
            lanes[j] = onMesh[j] && rh.hit.geomID[j] == geomID ? -1 : 0;
            onMesh[j] &= ~lanes[j];
        }
        meshSurface(ctx.scene.objects[size_t(ctx.embree.geometry(geomID).object)].mesh, settings, lanes,
                    rh.hit.primID, b1, b2, surf);
    }
    p.position = surf.position;
    p.normal = surf.normal;
    p.toEye = surf.toEye;
    const int32_t* visible = packetVisibility(ctx, p, surf.faceNormal, packet, shadowRays);
    PacketComponents c;
    shadePacket(ctx.scene.lights, ctx.scene.specularModel, p, visible, c);
    static_assert(sizeof(PacketComponents) == 12 * sizeof(float) * kLanes);
    selectLanes(packet, c.ambient.x, out.c.ambient.x, 12); // lanes shaded one by one keep theirs
    selectLanes(packet, surf.normal.x, out.normal.x, 3);
    selectLanes(packet, surf.depth, out.depth, 1);
    selectLanes(packet, surf.u, out.u, 1);
    selectLanes(packet, surf.v, out.v, 1);
}

void renderBlock(const Context& ctx, core::Frame& frame, int bx, int by, uint64_t& rays, uint64_t& shadowRays) {
    const int strata = ctx.rays.strata;
    const bool all = ctx.options.allLayers;
    const glm::vec3 bg = ctx.scene.background;
    const int w = ctx.scene.width, h = ctx.scene.height;
    const int rowsIn = std::min(kBlock, h - by), columnsIn = std::min(kBlock, w - bx);
    // One per thread, zeros at first: a packet without hits sets only its `hit` lanes (and its layers
    // when all are asked), and packetColour reads the rest through the hit mask.
    thread_local PacketSamples s{};
    // The layers kept from one packet (the pixel-centre one): normal, depth, object, uv.
    auto writeCentre = [&](const PacketSamples& c) {
        for (int r = 0; r < rowsIn; ++r) {
            const size_t row = size_t(by + r) * size_t(w) + size_t(bx);
            for (int q = 0; q < columnsIn; ++q) {
                const int k = r * kBlock + q;
                frame.normal[row + size_t(q)] = c.normal.get(k);
                frame.depth[row + size_t(q)] = c.depth[k];
                frame.object[row + size_t(q)] = c.object[k];
                frame.uv[row + size_t(q)] = glm::vec2(c.u[k], c.v[k]);
            }
        }
    };
    if (strata == 1) {
        // One sample per pixel: written straight from the packet, a row of the block at a time (the
        // sums below with one term and inv = 1 give exactly these values); only the colour unless
        // every layer is wanted.
        tracePacket(ctx, bx, by, 0, 0, s, rays, shadowRays);
        glm::vec4 colour[kLanes];
        packetColour(s.c, s.hit, bg, colour);
        for (int r = 0; r < rowsIn; ++r) {
            const size_t row = size_t(by + r) * size_t(w) + size_t(bx);
            if (columnsIn == kBlock) // a whole row: a copy of known size, inlined (no call per row)
                std::memcpy(frame.color.data() + row, colour + r * kBlock, kBlock * sizeof(glm::vec4));
            else
                std::memcpy(frame.color.data() + row, colour + r * kBlock, size_t(columnsIn) * sizeof(glm::vec4));
            if (!all) continue;
            for (int q = 0; q < columnsIn; ++q) {
                const int k = r * kBlock + q;
                frame.ambient[row + size_t(q)] = s.c.ambient.get(k);
                frame.diffuse[row + size_t(q)] = s.c.diffuse.get(k);
                frame.specular[row + size_t(q)] = s.c.specular.get(k);
                frame.emission[row + size_t(q)] = s.c.emission.get(k);
            }
        }
        if (all) writeCentre(s);
        return;
    }
    PacketComponents sum{};
    Lanes3 color{};
    alignas(64) float coverage[kLanes] = {};
    bool haveCentre = false;
    for (int sj = 0; sj < strata; ++sj) {
        for (int si = 0; si < strata; ++si) {
            tracePacket(ctx, bx, by, si, sj, s, rays, shadowRays);
            for (int k = 0; k < kLanes; ++k) {
                if (s.hit[k]) {
                    color.set(k, color.get(k) + s.total(k));
                    sum.ambient.set(k, sum.ambient.get(k) + s.c.ambient.get(k));
                    sum.diffuse.set(k, sum.diffuse.get(k) + s.c.diffuse.get(k));
                    sum.specular.set(k, sum.specular.get(k) + s.c.specular.get(k));
                    sum.emission.set(k, sum.emission.get(k) + s.c.emission.get(k));
                    coverage[k] += 1.0f;
                } else {
                    color.set(k, color.get(k) + bg);
                }
            }
            if (all && strata % 2 == 1 && si == strata / 2 && sj == strata / 2) {
                writeCentre(s);
                haveCentre = true;
            }
        }
    }
    // The object, depth, normal and uv layers keep the pixel-centre sample (an even grid has none
    // among its strata: one more packet through the centres).
    if (all && !haveCentre) {
        tracePacket(ctx, bx, by, strata, strata, s, rays, shadowRays);
        writeCentre(s);
    }
    const float inv = 1.0f / float(strata * strata);
    for (int r = 0; r < rowsIn; ++r) {
        const size_t row = size_t(by + r) * size_t(w) + size_t(bx);
        for (int q = 0; q < columnsIn; ++q) {
            const int k = r * kBlock + q;
            frame.color[row + size_t(q)] = glm::vec4(color.get(k) * inv, coverage[k] * inv);
            if (!all) continue;
            frame.ambient[row + size_t(q)] = sum.ambient.get(k) * inv;
            frame.diffuse[row + size_t(q)] = sum.diffuse.get(k) * inv;
            frame.specular[row + size_t(q)] = sum.specular.get(k) * inv;
            frame.emission[row + size_t(q)] = sum.emission.get(k) * inv;
        }
    }
}

} // namespace

core::Frame render(const core::Scene& scene, const RenderOptions& options, RenderStats* stats) {
    core::checkSpp(options.spp);
    core::checkImageSize(scene.width, scene.height);
    core::checkThreads(options.threads);

    // Limits TBB (our tiles and Embree's BVH build) to the requested number of threads.
    std::optional<tbb::global_control> limit;
    if (options.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, size_t(options.threads));

    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    const bool analytic = options.shading == core::ShadingMode::Exact;
    EmbreeScene embree(scene, analytic, options.threads, options.embreeMaxIsa);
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
        // Large enough to step over float rounding of the hit point (16 ulps of the farthest
        // coordinate), small against the scene: relative only, since an absolute floor would be
        // larger than a scene near 1e-8 and hide every light (FLT_MIN keeps it positive).
        ctx.shadowEpsilon =
            std::max({1e-5f * glm::length(ext), 1e-6f * glm::length(far), std::numeric_limits<float>::min()});
    }

    core::Frame frame;
    if (options.allLayers) {
        frame.resize(scene.width, scene.height, scene.background);
    } else {
        frame.width = scene.width;
        frame.height = scene.height;
        frame.color.assign(frame.pixelCount(), glm::vec4(scene.background, 0.0f));
    }

    const auto tFrame = Clock::now();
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
        stats->frameSeconds = std::chrono::duration<double>(tFrame - t1).count();
        stats->rays = rays.load();
        stats->shadowRays = shadowRays.load();
    }
    return frame;
}

} // namespace rt
