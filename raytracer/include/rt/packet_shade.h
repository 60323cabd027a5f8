#pragma once
// The local model of core::shade over a packet of 16 surface points at once, in float, as
// structure of arrays (the ray caster's hot path; core::shade stays the one-point form and the
// tests' double-precision closed form the oracle both answer to).
#include <cstdint>
#include <span>

#include "core/material.h"
#include "core/shading.h"

namespace rt {

constexpr int kLanes = 16; // one RTCRayHit16 packet: a 4x4 pixel block

// The lanes one vector instruction of the packet kernels covers on this CPU: 8 (a CPU with AVX2,
// AVX-512 included) or 4 (any other x86-64 CPU, and other architectures). Every width gives the
// same lanes, bit for bit (the kernels are built without FMA contraction).
int packetWidth();
// Lowers packetWidth() to `lanes` (4) where the CPU has more, for the tests that hold the widths
// against each other and for measurements; 0, or any other value, goes back to the CPU's width.
void limitPacketWidth(int lanes);

// Three float components over the lanes of a packet.
struct alignas(64) Lanes3 {
    float x[kLanes], y[kLanes], z[kLanes];
    void set(int k, const glm::vec3& v) { x[k] = v.x, y[k] = v.y, z[k] = v.z; }
    glm::vec3 get(int k) const { return {x[k], y[k], z[k]}; }
};

// core::SurfacePoint over a packet. Lanes that are not shaded hold any finite values.
struct PacketPoints {
    Lanes3 position, normal, toEye; // P, N (unit, after the two-sided flip), V
    Lanes3 ka, kd, ks, ke;
    alignas(64) float shininess[kLanes];
};

// core::Components over a packet.
struct PacketComponents {
    Lanes3 ambient, diffuse, specular, emission;
};

// core::shade at every lane, its pow as powPacket's (a lane's result depends on that lane's inputs
// only). visible: nullptr (every light reaches every lane), or one row of kLanes per light
// (0: light i is hidden from lane k; ambient rows are not read). uniform: nullptr (each lane's
// material is p's ka, kd, ks, ke and shininess), or the one material of every lane (those of p are
// then not read).
void shadePacket(std::span<const core::Light> lights, core::SpecularModel model, const PacketPoints& p,
                 const int32_t* visible, PacketComponents& out, const core::Material* uniform = nullptr);

// The pixel colour of every lane, in lane order: core::Components::total of `c` (in its order) with
// alpha 1 where hit[k] != 0, else (background, 0).
void packetColour(const PacketComponents& c, const int32_t* hit, const glm::vec3& background, glm::vec4* out);

// core::lightFactor at every lane: the factor (attenuation times cone, 1 for distant lights) and
// the unit direction towards the light (zero when P is the light's position); distance: from P to
// a point or spot light's position (infinity for a distant light).
void lightPacket(const core::Light& light, const Lanes3& position, Lanes3& toLight, float* factor, float* distance);

// pow(base, e) lane by lane for base >= 0 (0 where base == 0 and e > 0, 1 where e == 0), as the
// packet computes it where core::shade calls std::pow: for a whole e up to 64 by repeated squaring,
// relative error below 6e-8 e; otherwise by a polynomial, relative error below
// 2e-7 (1 + |e log2(base)|) for |e log2(base)| <= 64.
void powPacket(const float* base, const float* exponent, float* out);

} // namespace rt
