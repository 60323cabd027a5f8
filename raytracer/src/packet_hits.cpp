// A primary packet's ray set-up and its triangle hits' surface points in 16-lane float generic
// vectors, built for AVX-512, AVX2 and the x86-64 baseline (the loader picking one for the CPU),
// without contraction into FMA, so that every build gives the one-by-one operations' results.
#include "rt/packet_hits.h"

#include <algorithm>

#include "core/vector_clones.h"
#include "vector16.h"

namespace rt {

namespace {

using namespace vec;

// Lane k of a 4x4 block: four consecutive terms t[0..3] at t[k % 4] (by column) and t[k / 4] (by
// row), as four broadcasts blended in registers (GCC assembled the wider shuffles and initializers
// on the stack from narrower stores, and the wide load then waited for them).
[[gnu::always_inline]] inline F16 fourWays(const float* t, const I16& which) {
    return which == 0 ? splat(t[0]) : which == 1 ? splat(t[1]) : which == 2 ? splat(t[2]) : splat(t[3]);
}
const I16 kColumnOfLane{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
const I16 kRowOfLane{0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3};

SD_VECTOR_CLONES int raysLanes(const RayTables& tables, int bx, int by, int si, int sj, RTCRayHit16& rh,
                               int32_t* valid) {
    const V3 d{fourWays(tables.column(0, si) + bx, kColumnOfLane) + fourWays(tables.row(0, sj) + by, kRowOfLane),
               fourWays(tables.column(1, si) + bx, kColumnOfLane) + fourWays(tables.row(1, sj) + by, kRowOfLane),
               fourWays(tables.column(2, si) + bx, kColumnOfLane) + fourWays(tables.row(2, sj) + by, kRowOfLane)};
    const int columnsIn = std::min(4, tables.width - bx), rowsIn = std::min(4, tables.height - by);
    const I16 in = (kColumnOfLane < columnsIn) & (kRowOfLane < rowsIn);
    const I16 id{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
    const int count = columnsIn * rowsIn;
    const float near = tables.near, far = tables.far;
    const glm::vec3 eye = tables.eye;
    const F16 len = sqrtv(dot(d, d));
    const F16 inv = 1.0f / len;
    store(rh.ray.dir_x, d.x * inv);
    store(rh.ray.dir_y, d.y * inv);
    store(rh.ray.dir_z, d.z * inv);
    store(rh.ray.tnear, near * len);
    store(rh.ray.tfar, far * len);
    store(rh.ray.org_x, splat(eye.x));
    store(rh.ray.org_y, splat(eye.y));
    store(rh.ray.org_z, splat(eye.z));
    store(rh.ray.time, splat(0.0f));
    const I16 none = I16{} + int32_t(RTC_INVALID_GEOMETRY_ID), zero = I16{};
    std::memcpy(rh.ray.mask, &none, sizeof none); // ~0u: every geometry
    std::memcpy(rh.ray.id, &id, sizeof id);
    std::memcpy(rh.ray.flags, &zero, sizeof zero);
    std::memcpy(rh.hit.geomID, &none, sizeof none);
    std::memcpy(rh.hit.instID[0], &none, sizeof none);
    std::memcpy(valid, &in, sizeof in);
    return count;
}

SD_VECTOR_CLONES void meshLanes(const core::Mesh& m, const MeshHitSettings& s, const int32_t* lanes,
                                const uint32_t* prim, const float* b1In, const float* b2In, PacketSurface& out) {
    // Gather the three corners of each lane's triangle (lanes not asked for read triangle 0), lane by
    // lane, a corner's vector at a time: scalar loads (GCC makes no gather instructions of these
    // loops, and AVX-512 gathers measured no faster: the loads wait on memory).
    alignas(64) float q[3][3][kLanes], n[3][3][kLanes], t[3][2][kLanes], g[3][kLanes];
    const bool smooth = s.smooth && !m.normals.empty(), uv = s.uv && !m.uvs.empty();
    const bool needNg = !smooth || s.twoSided || s.faceNormal; // N, the flip or the caller reads it
    const bool haveNg = m.faceNormals.size() == m.triangles.size();
    for (int k = 0; k < kLanes; ++k) {
        const bool asked = !lanes || lanes[k];
        const uint32_t face = asked ? prim[k] : 0;
        const glm::uvec3 tri = m.triangles[face];
        for (int c = 0; c < 3; ++c) {
            const glm::vec3 p = m.positions[tri[c]];
            q[c][0][k] = p.x, q[c][1][k] = p.y, q[c][2][k] = p.z;
        }
        if (smooth)
            for (int c = 0; c < 3; ++c) {
                const glm::vec3 v = m.normals[tri[c]];
                n[c][0][k] = v.x, n[c][1][k] = v.y, n[c][2][k] = v.z;
            }
        if (uv)
            for (int c = 0; c < 3; ++c) {
                const glm::vec2 w = m.uvs[tri[c]];
                t[c][0][k] = w.x, t[c][1][k] = w.y;
            }
        if (needNg) {
            const glm::vec3 ng = haveNg ? m.faceNormals[face] : core::faceNormal(m, tri);
            g[0][k] = ng.x, g[1][k] = ng.y, g[2][k] = ng.z;
        } else {
            g[0][k] = g[1][k] = g[2][k] = 0.0f;
        }
    }
    auto lanes3 = [](const float (&a)[3][kLanes]) { return V3{load(a[0]), load(a[1]), load(a[2])}; };
    const F16 b1 = load(b1In), b2 = load(b2In), b0 = 1.0f - b1 - b2;
    auto blend = [&](const V3& a, const V3& b, const V3& c) { // b0 a + b1 b + b2 c, in glm's order
        return V3{b0 * a.x + b1 * b.x + b2 * c.x, b0 * a.y + b1 * b.y + b2 * c.y, b0 * a.z + b1 * b.z + b2 * c.z};
    };
    auto normalize = [](const V3& v) { // glm::normalize: v * inversesqrt(dot(v, v))
        const F16 inv = 1.0f / sqrtv(dot(v, v));
        return V3{v.x * inv, v.y * inv, v.z * inv};
    };
    const V3 P = blend(lanes3(q[0]), lanes3(q[1]), lanes3(q[2]));
    const V3 ng = lanes3(g);
    V3 N = smooth ? normalize(blend(lanes3(n[0]), lanes3(n[1]), lanes3(n[2]))) : ng;
    const V3 toEye{s.eye.x - P.x, s.eye.y - P.y, s.eye.z - P.z};
    const V3 V = normalize(toEye);
    if (s.twoSided) { // core::orientNormal
        const I16 back = dot(ng, V) < splat(0.0f);
        N = select(back, V3{-N.x, -N.y, -N.z}, N);
    }
    const V3 fromEye{P.x - s.eye.x, P.y - s.eye.y, P.z - s.eye.z};
    const F16 depth = fromEye.x * s.forward.x + fromEye.y * s.forward.y + fromEye.z * s.forward.z;

    F16 u = splat(0.0f), v = splat(0.0f);
    if (uv) {
        u = b0 * load(t[0][0]) + b1 * load(t[1][0]) + b2 * load(t[2][0]);
        v = b0 * load(t[0][1]) + b1 * load(t[1][1]) + b2 * load(t[2][1]);
    }
    if (!lanes) { // every lane: nothing of `out` to keep
        store3(out.position, P);
        store3(out.normal, N);
        store3(out.toEye, V);
        if (s.faceNormal) store3(out.faceNormal, ng);
        store(out.depth, depth);
        store(out.u, u);
        store(out.v, v);
        return;
    }
    const I16 mask = loadMask(lanes) != 0;
    store3(out.position, select(mask, P, load3(out.position)));
    store3(out.normal, select(mask, N, load3(out.normal)));
    store3(out.toEye, select(mask, V, load3(out.toEye)));
    if (s.faceNormal) store3(out.faceNormal, select(mask, ng, load3(out.faceNormal)));
    store(out.depth, mask ? depth : load(out.depth));
    store(out.u, mask ? u : load(out.u));
    store(out.v, mask ? v : load(out.v));
}

SD_VECTOR_CLONES void selectLanesV(const int32_t* lanes, const float* from, float* to, int arrays) {
    const I16 mask = loadMask(lanes) != 0;
    for (int i = 0; i < arrays; ++i) store(to + i * kLanes, mask ? load(from + i * kLanes) : load(to + i * kLanes));
}

SD_VECTOR_CLONES void maskLanesV(const int32_t* lanes, const float* from, float* to, int arrays) {
    const I16 mask = loadMask(lanes) != 0;
    for (int i = 0; i < arrays; ++i) store(to + i * kLanes, mask ? load(from + i * kLanes) : splat(0.0f));
}

} // namespace

int packetRays(const RayTables& tables, int bx, int by, int si, int sj, RTCRayHit16& rh, int32_t* valid) {
    return raysLanes(tables, bx, by, si, sj, rh, valid);
}

void meshSurface(const core::Mesh& mesh, const MeshHitSettings& settings, const int32_t* lanes, const uint32_t* prim,
                 const float* b1, const float* b2, PacketSurface& out) {
    meshLanes(mesh, settings, lanes, prim, b1, b2, out);
}

void selectLanes(const int32_t* lanes, const float* from, float* to, int arrays) {
    selectLanesV(lanes, from, to, arrays);
}

void maskLanes(const int32_t* lanes, const float* from, float* to, int arrays) { maskLanesV(lanes, from, to, arrays); }

} // namespace rt
