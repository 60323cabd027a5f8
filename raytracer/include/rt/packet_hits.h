#pragma once
// A primary packet's rays and its triangle hits in float, lane by lane in generic vectors: the
// set-up of the 16 rays of a 4x4 pixel block from the ray tables, and the surface point of every
// lane that hit one triangle mesh (the ray caster's hot path around the traversal; the one-by-one
// path of render.cpp stays the form they answer to).
#include <cstdint>

#include <embree3/rtcore.h>

#include "core/scene.h"
#include "rt/packet_shade.h"
#include "rt/ray_tables.h"

namespace rt {

// The 16 rays of the 4x4 block at pixel (bx, by), stratum (si, sj) of `tables`: lane k is column
// bx + k % 4 and row by + k / 4, with RayTables::ray's direction, tNear and tFar bit for bit;
// every other field as rtcIntersect16 wants it before a trace (origin the eye, no hit). valid[k]
// is -1 for the lanes inside the image, else 0. Returns the number of valid lanes.
int packetRays(const RayTables& tables, int bx, int by, int si, int sj, RTCRayHit16& rh, int32_t* valid);

// The lanes of the traced packet `h` that hit a geometry: hit[k] = -1 where valid[k] != 0 and Embree
// found one, else 0. Returns how many; `geometry` is the geomID that every one of them hit, or
// RTC_INVALID_GEOMETRY_ID where they hit more than one (or none).
int hitLanes(const int32_t* valid, const RTCHit16& h, int32_t* hit, unsigned& geometry);

// A packet's triangle hits in the form meshSurface takes for every lane: Embree's primID, u and v
// at the lanes with hit[k] != 0, triangle 0 at barycentrics (0, 0) at the others. Returns whether a
// lane with a hit has u = v = 0 (see meshBarycentrics in render.cpp).
bool wholePacketHits(const int32_t* hit, const RTCHit16& h, uint32_t* prim, float* b1, float* b2);

// A packet's surface points, structure of arrays.
struct PacketSurface {
    Lanes3 position, normal, toEye; // P, N (unit, after the two-sided flip), V (unit, towards the eye)
    Lanes3 faceNormal;              // ng, unit, not flipped (written only when MeshHitSettings::faceNormal)
    alignas(64) float depth[kLanes]; // view depth: (P - eye) . forward
    alignas(64) float u[kLanes], v[kLanes]; // texture coordinates (0 without them or unless asked)
};

// What a mesh hit's surface point depends on besides the hit.
struct MeshHitSettings {
    glm::vec3 eye{0}, forward{0}; // the camera; forward unit
    bool smooth = true;           // interpolate the vertex normals (else, as `flat` or without them, ng)
    bool twoSided = false;        // core::orientNormal: N faces the eye
    bool uv = false;              // interpolate the texture coordinates
    bool faceNormal = true;       // write PacketSurface::faceNormal (what the two-sided flip and the
                                  // shadow rays read; flat or without vertex normals it is N anyway)
};

// The surface points of the lanes k with lanes[k] != 0, hits of triangle prim[k] of `mesh` at
// Embree's barycentrics (b1[k], b2[k]), written into those lanes of `out` (the others are left as
// they are): P = b0 p0 + b1 p1 + b2 p2, ng the unit face normal (core::computeFaceNormals, or in
// double where the mesh has none), N the normalized interpolated vertex normal, V, depth, uv (0
// unless asked for and the mesh has them). lanes == nullptr: every lane, `out` written whole (no
// lane of it read), so prim, b1 and b2 must name a triangle and finite barycentrics at every lane.
void meshSurface(const core::Mesh& mesh, const MeshHitSettings& settings, const int32_t* lanes, const uint32_t* prim,
                 const float* b1, const float* b2, PacketSurface& out);

// to[i * kLanes + k] = from[i * kLanes + k] for i < arrays at the lanes k with lanes[k] != 0: a
// packet's results (consecutive arrays of kLanes floats, such as a Lanes3) kept lane by lane.
void selectLanes(const int32_t* lanes, const float* from, float* to, int arrays);

// to[i * kLanes + k] = lanes[k] != 0 ? from[i * kLanes + k] : 0 for i < arrays: a packet's results
// with zeros at the other lanes (`to` not read).
void maskLanes(const int32_t* lanes, const float* from, float* to, int arrays);

} // namespace rt
