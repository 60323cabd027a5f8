// core::shade over a 16-lane packet in float generic vectors: one AVX-512 register per quantity,
// two AVX2 or four SSE2 ones (built for all three, the loader picking one for the CPU).
#include "rt/packet_shade.h"

#include <cmath>
#include <cstring>
#include <limits>
#include "core/vector_clones.h"
#include "vector16.h"

namespace rt {

namespace {

using namespace vec;

// log2 of x > 0 (normal): the exponent, and the mantissa m in [sqrt(1/2), sqrt(2)) by the series
// ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.172, to s^11 (error < 1e-9).
[[gnu::always_inline]] inline F16 log2v(F16 x) {
    const I16 b = bits<I16>(x);
    I16 e = ((b >> 23) & 0xff) - 127;
    F16 m = bits<F16>((b & 0x7fffff) | 0x3f800000); // [1, 2)
    const I16 big = m > splat(1.41421356f);
    m = big ? m * 0.5f : m;
    e = e - big; // big is -1 where true
    const F16 s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
    const F16 ln = s * (2.0f + s2 * (2.0f / 3.0f + s2 * (2.0f / 5.0f + s2 * (2.0f / 7.0f + s2 * (2.0f / 9.0f + s2 * (2.0f / 11.0f))))));
    return __builtin_convertvector(e, F16) + ln * 1.44269504088896341f;
}

// 2^y for y in [-126, 127] (clamped there): 2^floor(y) from the exponent bits times
// 2^(f - 1/2) sqrt(2), f the fraction, by its Taylor series to degree 7 (error < 1e-8).
[[gnu::always_inline]] inline F16 exp2v(F16 y) {
    y = y < splat(-126.0f) ? splat(-126.0f) : y;
    y = y > splat(127.0f) ? splat(127.0f) : y;
    I16 i = __builtin_convertvector(y, I16); // towards zero
    i = i + (__builtin_convertvector(i, F16) > y); // -1 where that rounded up: floor
    const F16 g = (y - __builtin_convertvector(i, F16) - 0.5f) * 0.693147180559945309f;
    const F16 p = 1.0f + g * (1.0f + g * (1.0f / 2 + g * (1.0f / 6 + g * (1.0f / 24 + g * (1.0f / 120 + g * (1.0f / 720 + g * (1.0f / 5040)))))));
    return p * 1.41421356237309505f * bits<F16>((i + 127) << 23);
}

// pow(base, e) for base >= 0: 0 where base == 0 and e > 0, 1 where e == 0.
[[gnu::always_inline]] inline F16 powv(F16 base, F16 e) {
    const F16 r = exp2v(e * log2v(base > splat(1e-30f) ? base : splat(1e-30f)));
    return e == splat(0.0f) ? splat(1.0f) : (base > splat(0.0f) ? r : splat(0.0f));
}

// pow(base, e) for base >= 0 as powv, lane by lane: by repeated squaring where e is a whole number
// up to kMaxSquared (one rounding per multiply; relative error below 6e-8 e, where the polynomial's
// bound grows with e log2(base) instead), else powv. Each lane's result depends on its own base and
// exponent only.
constexpr int kMaxSquared = 64;
[[gnu::always_inline]] inline F16 powAny(F16 base, F16 e) {
    const I16 inRange = (e >= splat(0.0f)) & (e <= splat(float(kMaxSquared))); // false for NaN
    const I16 n = __builtin_convertvector(inRange ? e : splat(0.0f), I16);
    const I16 whole = inRange & (__builtin_convertvector(n, F16) == e);
    int used = 0; // every lane's exponent's bits: no squaring past the highest (it changes no r)
    for (int k = 0; k < kLanes; ++k) used |= n[k];
    F16 r = splat(1.0f), b = base;
    for (int bit = 1; bit <= used; bit <<= 1) {
        r = (n & bit) != 0 ? r * b : r;
        b *= b;
    }
    bool all = true;
    for (int k = 0; k < kLanes; ++k) all = all && whole[k];
    return all ? r : (whole ? r : powv(base, e));
}

// core::lightFactor for a point, spot or distant light. A switch without default, so that a light
// type added to the enum fails the build here too (-Werror=switch) instead of being shaded as a spot.
[[gnu::always_inline]] inline F16 lightv(const core::Light& light, const V3& P, V3& L, F16& dist) {
    switch (light.type) {
    case core::LightType::Ambient: // no direction: shadeLanes adds it before calling here
        L = {splat(0.0f), splat(0.0f), splat(0.0f)};
        dist = splat(0.0f);
        return splat(0.0f);
    case core::LightType::Distant:
        L = {splat(-light.direction.x), splat(-light.direction.y), splat(-light.direction.z)};
        dist = splat(std::numeric_limits<float>::infinity());
        return splat(1.0f);
    case core::LightType::Point:
    case core::LightType::Spot:
        break;
    }
    const V3 d{light.position.x - P.x, light.position.y - P.y, light.position.z - P.z};
    dist = sqrtv(dot(d, d));
    const I16 away = dist > splat(0.0f);
    const F16 inv = 1.0f / (away ? dist : splat(1.0f));
    L = {away ? d.x * inv : splat(0.0f), away ? d.y * inv : splat(0.0f), away ? d.z * inv : splat(0.0f)};
    const glm::vec3& k = light.attenuation;
    F16 att = 1.0f / (k.x + k.y * dist + k.z * dist * dist);
    if (light.type == core::LightType::Point) return att;
    // core::spotFactor: zero outside the cone, linear in the cosine between the angles, pow(c, e).
    const F16 c = -(L.x * light.direction.x + L.y * light.direction.y + L.z * light.direction.z);
    const float span = light.cosInner - light.cosOuter;
    F16 spot = c >= splat(light.cosInner) ? splat(1.0f) : (c - light.cosOuter) / (span != 0.0f ? span : 1.0f);
    spot = c < splat(light.cosOuter) ? splat(0.0f) : spot;
    if (light.exponent > 0)
        spot *= powAny(c > splat(0.0f) ? c : splat(0.0f), splat(light.exponent));
    return att * spot;
}

SD_VECTOR_CLONES void shadeLanes(std::span<const core::Light> lights, core::SpecularModel model,
                                 const PacketPoints& p, const int32_t* visible, PacketComponents& out) {
    const V3 P = load3(p.position), N = load3(p.normal), V = load3(p.toEye);
    const V3 ka = load3(p.ka), kd = load3(p.kd), ks = load3(p.ks);
    const F16 shininess = load(p.shininess);
    V3 ambient{}, diffuse{}, specular{};
    for (size_t i = 0; i < lights.size(); ++i) {
        const core::Light& light = lights[i];
        if (light.type == core::LightType::Ambient) {
            ambient.x += ka.x * light.color.x;
            ambient.y += ka.y * light.color.y;
            ambient.z += ka.z * light.color.z;
            continue;
        }
        V3 L;
        F16 dist;
        F16 factor = lightv(light, P, L, dist);
        if (visible) {
            I16 seen;
            std::memcpy(&seen, visible + i * kLanes, sizeof seen);
            factor = seen != 0 ? factor : splat(0.0f);
        }
        const F16 nDotL = dot(N, L);
        const F16 lit = nDotL > splat(0.0f) ? nDotL : splat(0.0f);
        F16 base;
        if (model == core::SpecularModel::Phong) {
            const F16 twice = 2.0f * nDotL;
            const V3 r{twice * N.x - L.x, twice * N.y - L.y, twice * N.z - L.z};
            base = dot(r, V);
        } else {
            const V3 h{L.x + V.x, L.y + V.y, L.z + V.z};
            base = dot(N, h) / sqrtv(dot(h, h));
        }
        // Never pow(0, 0) and never pow(negative, f): no highlight on the unlit side.
        const I16 highlight = (nDotL > splat(0.0f)) & (base > splat(0.0f));
        const F16 s = highlight ? powAny(highlight ? base : splat(1.0f), shininess) : splat(0.0f);
        const F16 fd = factor * lit, fs = factor * s;
        diffuse.x += kd.x * light.diffuse.x * fd;
        diffuse.y += kd.y * light.diffuse.y * fd;
        diffuse.z += kd.z * light.diffuse.z * fd;
        specular.x += ks.x * light.specular.x * fs;
        specular.y += ks.y * light.specular.y * fs;
        specular.z += ks.z * light.specular.z * fs;
    }
    store3(out.ambient, ambient);
    store3(out.diffuse, diffuse);
    store3(out.specular, specular);
    store3(out.emission, load3(p.ke));
}

SD_VECTOR_CLONES void lightLanes(const core::Light& light, const Lanes3& position, Lanes3& toLight, float* factor,
                                 float* distance) {
    V3 L;
    F16 dist;
    store(factor, lightv(light, load3(position), L, dist));
    store3(toLight, L);
    store(distance, dist);
}

SD_VECTOR_CLONES void powLanes(const float* base, const float* exponent, float* out) {
    store(out, powAny(load(base), load(exponent)));
}

SD_VECTOR_CLONES void colourLanes(const PacketComponents& c, const int32_t* hit, const glm::vec3& background,
                                  glm::vec4* out) {
    const V3 e = load3(c.emission), a = load3(c.ambient), d = load3(c.diffuse), s = load3(c.specular);
    const I16 lit = loadMask(hit) != 0;
    alignas(64) float r[kLanes], g[kLanes], b[kLanes], alpha[kLanes];
    store(r, lit ? e.x + a.x + d.x + s.x : splat(background.x));
    store(g, lit ? e.y + a.y + d.y + s.y : splat(background.y));
    store(b, lit ? e.z + a.z + d.z + s.z : splat(background.z));
    store(alpha, lit ? splat(1.0f) : splat(0.0f));
    for (int k = 0; k < kLanes; ++k) out[k] = glm::vec4(r[k], g[k], b[k], alpha[k]);
}

} // namespace

void packetColour(const PacketComponents& c, const int32_t* hit, const glm::vec3& background, glm::vec4* out) {
    colourLanes(c, hit, background, out);
}

void shadePacket(std::span<const core::Light> lights, core::SpecularModel model, const PacketPoints& p,
                 const int32_t* visible, PacketComponents& out) {
    shadeLanes(lights, model, p, visible, out);
}

void lightPacket(const core::Light& light, const Lanes3& position, Lanes3& toLight, float* factor, float* distance) {
    lightLanes(light, position, toLight, factor, distance);
}

void broadcastMaterial(const core::Material& mat, PacketPoints& p) {
    auto fill = [](Lanes3& l, const glm::vec3& v) {
        store(l.x, splat(v.x));
        store(l.y, splat(v.y));
        store(l.z, splat(v.z));
    };
    fill(p.ka, mat.ambient);
    fill(p.kd, mat.diffuse);
    fill(p.ks, mat.specular);
    fill(p.ke, mat.emission);
    store(p.shininess, splat(mat.shininess));
}

void powPacket(const float* base, const float* exponent, float* out) { powLanes(base, exponent, out); }

} // namespace rt
