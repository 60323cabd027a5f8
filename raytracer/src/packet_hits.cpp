// A primary packet's ray set-up and its triangle hits' surface points in float vectors of the CPU's
// width (packet_lanes.h), without contraction into FMA, so that every width gives the one-by-one
// operations' results.
#include "rt/packet_hits.h"

#include <algorithm>
#include <cstdint>

#include "packet_lanes.h"

namespace rt {

namespace {

// Lane k of a 4x4 block: its column k % 4 and its row k / 4.
alignas(64) constexpr int32_t kColumnOfLane[kLanes]{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
alignas(64) constexpr int32_t kRowOfLane[kLanes]{0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3};
alignas(64) constexpr int32_t kLaneId[kLanes]{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

// What hitLanes gathers over a packet's lanes: the number of hits and the least and greatest geomID
// among them.
struct HitTally {
    int32_t hits = 0;
    int32_t lowest = INT32_MAX, highest = -1;
};

// The kernels of this file over N lanes from lane o (vec::runLanes runs them over the packet).
template <int N>
struct Hits : vec::Lanes<N> {
    SD_LANES_NAMES(N);

    // Four consecutive terms t[0..3] at lane k: t[which[k]], as four broadcasts blended in registers
    // (GCC assembled the wider shuffles and initializers on the stack from narrower stores, and the
    // wide load then waited for them).
    [[gnu::always_inline]] static F fourWays(const float* t, const I& which) {
        return which == 0 ? splat(t[0]) : which == 1 ? splat(t[1]) : which == 2 ? splat(t[2]) : splat(t[3]);
    }

    // packetRays, but its count.
    [[gnu::always_inline]] void operator()(const RayTables& tables, int bx, int by, int si, int sj, RTCRayHit16& rh,
                                           int32_t* valid) const {
        const I column = loadMask(kColumnOfLane), row = loadMask(kRowOfLane);
        const V3 d{fourWays(tables.column(0, si) + bx, column) + fourWays(tables.row(0, sj) + by, row),
                   fourWays(tables.column(1, si) + bx, column) + fourWays(tables.row(1, sj) + by, row),
                   fourWays(tables.column(2, si) + bx, column) + fourWays(tables.row(2, sj) + by, row)};
        const int columnsIn = std::min(4, tables.width - bx), rowsIn = std::min(4, tables.height - by);
        const I in = (column < columnsIn) & (row < rowsIn);
        const float near = tables.near, far = tables.far;
        const glm::vec3 eye = tables.eye;
        const F len = sqrtv(dot(d, d));
        const F inv = 1.0f / len;
        store(rh.ray.dir_x, d.x * inv);
        store(rh.ray.dir_y, d.y * inv);
        store(rh.ray.dir_z, d.z * inv);
        store(rh.ray.tnear, near * len);
        store(rh.ray.tfar, far * len);
        store(rh.ray.org_x, splat(eye.x));
        store(rh.ray.org_y, splat(eye.y));
        store(rh.ray.org_z, splat(eye.z));
        store(rh.ray.time, splat(0.0f));
        const I none = splatMask(int32_t(RTC_INVALID_GEOMETRY_ID));
        storeMask(reinterpret_cast<int32_t*>(rh.ray.mask), none); // ~0u: every geometry
        storeMask(reinterpret_cast<int32_t*>(rh.ray.id), loadMask(kLaneId));
        storeMask(reinterpret_cast<int32_t*>(rh.ray.flags), splatMask(0));
        storeMask(reinterpret_cast<int32_t*>(rh.hit.geomID), none);
        storeMask(reinterpret_cast<int32_t*>(rh.hit.instID[0]), none);
        storeMask(valid, in);
    }

    // meshSurface.
    [[gnu::always_inline]] void operator()(const core::Mesh& m, const MeshHitSettings& s, const int32_t* lanes,
                                           const uint32_t* prim, const float* b1In, const float* b2In,
                                           PacketSurface& out) const {
        // Gather the three corners of each lane's triangle (lanes not asked for read triangle 0),
        // lane by lane, a corner's vector at a time: scalar loads (GCC makes no gather instructions of
        // these loops, and AVX-512 gathers measured no faster: the loads wait on memory). The
        // triangles first, in a loop of their own, then their corners: each lane's corner loads wait
        // for its triangle, and a loop of one lane at a time kept only two or three lanes' cache
        // misses in flight.
        alignas(64) float q[3][3][N], n[3][3][N], t[3][2][N], g[3][N];
        const bool smooth = s.smooth && !m.normals.empty(), uv = s.uv && !m.uvs.empty();
        const bool needNg = !smooth || s.twoSided || s.faceNormal; // N, the flip or the caller reads it
        const bool haveNg = m.faceNormals.size() == m.triangles.size();
        // Read through references, not copies (GCC copied each glm::vec3 through the stack).
        auto put = [](float (&to)[3][N], int j, const glm::vec3& v) { to[0][j] = v.x, to[1][j] = v.y, to[2][j] = v.z; };
        uint32_t corner[3][N];
        for (int j = 0; j < N; ++j) {
            const int k = o + j;
            const uint32_t face = !lanes || lanes[k] ? prim[k] : 0;
            const glm::uvec3& tri = m.triangles[face];
            corner[0][j] = tri.x, corner[1][j] = tri.y, corner[2][j] = tri.z;
            if (!needNg) put(g, j, glm::vec3(0.0f));
            else if (haveNg) put(g, j, m.faceNormals[face]);
            else put(g, j, core::faceNormal(m, tri));
        }
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < N; ++j) put(q[c], j, m.positions[corner[c][j]]);
        if (smooth)
            for (int c = 0; c < 3; ++c)
                for (int j = 0; j < N; ++j) put(n[c], j, m.normals[corner[c][j]]);
        if (uv)
            for (int c = 0; c < 3; ++c)
                for (int j = 0; j < N; ++j) {
                    const glm::vec2& w = m.uvs[corner[c][j]];
                    t[c][0][j] = w.x, t[c][1][j] = w.y;
                }
        auto local = [](const float (&a)[N]) { // the gathered arrays start at lane o
            F v;
            std::memcpy(&v, a, sizeof v);
            return v;
        };
        auto lanes3 = [&](const float (&a)[3][N]) { return V3{local(a[0]), local(a[1]), local(a[2])}; };
        const F b1 = load(b1In), b2 = load(b2In), b0 = 1.0f - b1 - b2;
        auto blend = [&](const V3& a, const V3& b, const V3& c) { // b0 a + b1 b + b2 c, in glm's order
            return V3{b0 * a.x + b1 * b.x + b2 * c.x, b0 * a.y + b1 * b.y + b2 * c.y, b0 * a.z + b1 * b.z + b2 * c.z};
        };
        auto normalize = [](const V3& v) { // glm::normalize: v * inversesqrt(dot(v, v))
            const F inv = 1.0f / sqrtv(dot(v, v));
            return V3{v.x * inv, v.y * inv, v.z * inv};
        };
        const V3 P = blend(lanes3(q[0]), lanes3(q[1]), lanes3(q[2]));
        const V3 ng = lanes3(g);
        V3 Nn = smooth ? normalize(blend(lanes3(n[0]), lanes3(n[1]), lanes3(n[2]))) : ng;
        const V3 toEye{s.eye.x - P.x, s.eye.y - P.y, s.eye.z - P.z};
        const V3 V = normalize(toEye);
        if (s.twoSided) { // core::orientNormal
            const I back = dot(ng, V) < splat(0.0f);
            Nn = select(back, V3{-Nn.x, -Nn.y, -Nn.z}, Nn);
        }
        const V3 fromEye{P.x - s.eye.x, P.y - s.eye.y, P.z - s.eye.z};
        const F depth = fromEye.x * s.forward.x + fromEye.y * s.forward.y + fromEye.z * s.forward.z;

        F u = splat(0.0f), v = splat(0.0f);
        if (uv) {
            u = b0 * local(t[0][0]) + b1 * local(t[1][0]) + b2 * local(t[2][0]);
            v = b0 * local(t[0][1]) + b1 * local(t[1][1]) + b2 * local(t[2][1]);
        }
        if (!lanes) { // every lane: nothing of `out` to keep
            store3(out.position, P);
            store3(out.normal, Nn);
            store3(out.toEye, V);
            if (s.faceNormal) store3(out.faceNormal, ng);
            store(out.depth, depth);
            store(out.u, u);
            store(out.v, v);
            return;
        }
        const I mask = loadMask(lanes) != 0;
        store3(out.position, select(mask, P, load3(out.position)));
        store3(out.normal, select(mask, Nn, load3(out.normal)));
        store3(out.toEye, select(mask, V, load3(out.toEye)));
        if (s.faceNormal) store3(out.faceNormal, select(mask, ng, load3(out.faceNormal)));
        store(out.depth, mask ? depth : load(out.depth));
        store(out.u, mask ? u : load(out.u));
        store(out.v, mask ? v : load(out.v));
    }

    // hitLanes, one call per N lanes into `tally`.
    [[gnu::always_inline]] void operator()(const int32_t* valid, const RTCHit16& h, int32_t* hitOut,
                                           HitTally& tally) const {
        const I geometry = loadMask(reinterpret_cast<const int32_t*>(h.geomID));
        const I hit = (loadMask(valid) != 0) & (geometry != splatMask(int32_t(RTC_INVALID_GEOMETRY_ID)));
        storeMask(hitOut, hit);
        tally.hits -= sumLanes(hit); // -1 per hit
        tally.lowest = std::min(tally.lowest, minLanes(hit ? geometry : splatMask(INT32_MAX)));
        tally.highest = std::max(tally.highest, maxLanes(hit ? geometry : splatMask(-1)));
    }

    // wholePacketHits, one call per N lanes into `atP0`.
    [[gnu::always_inline]] void operator()(const int32_t* hitIn, const RTCHit16& h, uint32_t* prim, float* b1,
                                           float* b2, int32_t& atP0) const {
        const I hit = loadMask(hitIn) != 0;
        const F u = hit ? load(h.u) : splat(0.0f), v = hit ? load(h.v) : splat(0.0f);
        storeMask(reinterpret_cast<int32_t*>(prim), hit ? loadMask(reinterpret_cast<const int32_t*>(h.primID)) : splatMask(0));
        store(b1, u);
        store(b2, v);
        atP0 |= orLanes(hit & (u == 0.0f) & (v == 0.0f));
    }

    // selectLanes (keep = true) and maskLanes (keep = false).
    [[gnu::always_inline]] void operator()(const int32_t* lanes, const float* from, float* to, int arrays,
                                           bool keep) const {
        const I mask = loadMask(lanes) != 0;
        for (int i = 0; i < arrays; ++i)
            store(to + i * kLanes, mask ? load(from + i * kLanes) : keep ? load(to + i * kLanes) : splat(0.0f));
    }
};

} // namespace

int packetRays(const RayTables& tables, int bx, int by, int si, int sj, RTCRayHit16& rh, int32_t* valid) {
    vec::runLanes<Hits>(tables, bx, by, si, sj, rh, valid);
    return std::min(4, tables.width - bx) * std::min(4, tables.height - by);
}

void meshSurface(const core::Mesh& mesh, const MeshHitSettings& settings, const int32_t* lanes, const uint32_t* prim,
                 const float* b1, const float* b2, PacketSurface& out) {
    vec::runLanes<Hits>(mesh, settings, lanes, prim, b1, b2, out);
}

int hitLanes(const int32_t* valid, const RTCHit16& h, int32_t* hit, unsigned& geometry) {
    HitTally tally;
    vec::runLanes<Hits>(valid, h, hit, tally);
    geometry = tally.hits > 0 && tally.lowest == tally.highest ? unsigned(tally.lowest) : RTC_INVALID_GEOMETRY_ID;
    return tally.hits;
}

bool wholePacketHits(const int32_t* hit, const RTCHit16& h, uint32_t* prim, float* b1, float* b2) {
    int32_t atP0 = 0;
    vec::runLanes<Hits>(hit, h, prim, b1, b2, atP0);
    return atP0 != 0;
}

void selectLanes(const int32_t* lanes, const float* from, float* to, int arrays) {
    vec::runLanes<Hits>(lanes, from, to, arrays, true);
}

void maskLanes(const int32_t* lanes, const float* from, float* to, int arrays) {
    vec::runLanes<Hits>(lanes, from, to, arrays, false);
}

} // namespace rt
