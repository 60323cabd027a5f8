// core::shade over a 16-lane packet in float vectors of the CPU's width (packet_lanes.h: 8 lanes
// at a time with AVX2, 4 otherwise), and the choice of that width.
#include "rt/packet_shade.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include "packet_lanes.h"

namespace rt {

namespace {

// The kernels of this file over N lanes from lane o (vec::runLanes runs them over the packet).
template <int N>
struct Shade : vec::Lanes<N> {
    SD_LANES_NAMES(N);

    // log2 of x > 0 (normal): the exponent, and the mantissa m in [sqrt(1/2), sqrt(2)) by the series
    // ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.172, to s^11 (error < 1e-9).
    [[gnu::always_inline]] static F log2v(F x) {
        const I b = vec::bits<I>(x);
        I e = ((b >> 23) & 0xff) - 127;
        F m = vec::bits<F>((b & 0x7fffff) | 0x3f800000); // [1, 2)
        const I big = m > splat(1.41421356f);
        m = big ? m * 0.5f : m;
        e = e - big; // big is -1 where true
        const F s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
        const F ln = s * (2.0f + s2 * (2.0f / 3.0f + s2 * (2.0f / 5.0f + s2 * (2.0f / 7.0f + s2 * (2.0f / 9.0f + s2 * (2.0f / 11.0f))))));
        return __builtin_convertvector(e, F) + ln * 1.44269504088896341f;
    }

    // 2^y for y in [-126, 127] (clamped there): 2^floor(y) from the exponent bits times
    // 2^(f - 1/2) sqrt(2), f the fraction, by its Taylor series to degree 7 (error < 1e-8).
    [[gnu::always_inline]] static F exp2v(F y) {
        y = y < splat(-126.0f) ? splat(-126.0f) : y;
        y = y > splat(127.0f) ? splat(127.0f) : y;
        I i = __builtin_convertvector(y, I); // towards zero
        i = i + (__builtin_convertvector(i, F) > y); // -1 where that rounded up: floor
        const F g = (y - __builtin_convertvector(i, F) - 0.5f) * 0.693147180559945309f;
        const F p = 1.0f + g * (1.0f + g * (1.0f / 2 + g * (1.0f / 6 + g * (1.0f / 24 + g * (1.0f / 120 + g * (1.0f / 720 + g * (1.0f / 5040)))))));
        return p * 1.41421356237309505f * vec::bits<F>((i + 127) << 23);
    }

    // pow(base, e) for base >= 0: 0 where base == 0 and e > 0, 1 where e == 0.
    [[gnu::always_inline]] static F powv(F base, F e) {
        const F r = exp2v(e * log2v(base > splat(1e-30f) ? base : splat(1e-30f)));
        return e == splat(0.0f) ? splat(1.0f) : (base > splat(0.0f) ? r : splat(0.0f));
    }

    // pow(base, e) for base >= 0 as powv, lane by lane: by repeated squaring where e is a whole
    // number up to kMaxSquared (one rounding per multiply; relative error below 6e-8 e, where the
    // polynomial's bound grows with e log2(base) instead), else powv. Each lane's result depends on
    // its own base and exponent only.
    static constexpr int kMaxSquared = 64;
    [[gnu::always_inline]] static F powAny(F base, F e) {
        const I inRange = (e >= splat(0.0f)) & (e <= splat(float(kMaxSquared))); // false for NaN
        const I n = __builtin_convertvector(inRange ? e : splat(0.0f), I);
        const I whole = inRange & (__builtin_convertvector(n, F) == e);
        const int used = orLanes(n); // the lanes' exponents' bits: no squaring past the highest (it changes no r)
        F r = splat(1.0f), b = base;
        for (int bit = 1; bit <= used; bit <<= 1) {
            r = (n & bit) != 0 ? r * b : r;
            b *= b;
        }
        return andLanes(whole) != 0 ? r : (whole ? r : powv(base, e));
    }

    // core::lightFactor for a point, spot or distant light. A switch without default, so that a
    // light type added to the enum fails the build here too (-Werror=switch) instead of being shaded
    // as a spot.
    [[gnu::always_inline]] static F lightv(const core::Light& light, const V3& P, V3& L, F& dist) {
        switch (light.type) {
        case core::LightType::Ambient: // no direction: the shading adds it before calling here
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
        const I away = dist > splat(0.0f);
        const F inv = 1.0f / (away ? dist : splat(1.0f));
        L = {away ? d.x * inv : splat(0.0f), away ? d.y * inv : splat(0.0f), away ? d.z * inv : splat(0.0f)};
        const glm::vec3& k = light.attenuation;
        F att = 1.0f / (k.x + k.y * dist + k.z * dist * dist);
        if (light.type == core::LightType::Point) return att;
        // core::spotFactor: zero outside the cone, linear in the cosine between the angles, pow(c, e).
        const F c = -(L.x * light.direction.x + L.y * light.direction.y + L.z * light.direction.z);
        const float span = light.cosInner - light.cosOuter;
        F spot = c >= splat(light.cosInner) ? splat(1.0f) : (c - light.cosOuter) / (span != 0.0f ? span : 1.0f);
        spot = c < splat(light.cosOuter) ? splat(0.0f) : spot;
        if (light.exponent > 0) spot *= powAny(c > splat(0.0f) ? c : splat(0.0f), splat(light.exponent));
        return att * spot;
    }

    [[gnu::always_inline]] static V3 splat3(const glm::vec3& v) { return {splat(v.x), splat(v.y), splat(v.z)}; }

    // shadePacket.
    [[gnu::always_inline]] void operator()(std::span<const core::Light> lights, core::SpecularModel model,
                                           const PacketPoints& p, const int32_t* visible, PacketComponents& out,
                                           const core::Material* uniform) const {
        const V3 P = load3(p.position), Nn = load3(p.normal), V = load3(p.toEye);
        const V3 ka = uniform ? splat3(uniform->ambient) : load3(p.ka);
        const V3 kd = uniform ? splat3(uniform->diffuse) : load3(p.kd);
        const V3 ks = uniform ? splat3(uniform->specular) : load3(p.ks);
        const F shininess = uniform ? splat(uniform->shininess) : load(p.shininess);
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
            F dist;
            F factor = lightv(light, P, L, dist);
            if (visible) factor = loadMask(visible + i * kLanes) != 0 ? factor : splat(0.0f);
            const F nDotL = dot(Nn, L);
            const F lit = nDotL > splat(0.0f) ? nDotL : splat(0.0f);
            F base;
            if (model == core::SpecularModel::Phong) {
                const F twice = 2.0f * nDotL;
                const V3 r{twice * Nn.x - L.x, twice * Nn.y - L.y, twice * Nn.z - L.z};
                base = dot(r, V);
            } else {
                const V3 h{L.x + V.x, L.y + V.y, L.z + V.z};
                base = dot(Nn, h) / sqrtv(dot(h, h));
            }
            // Never pow(0, 0) and never pow(negative, f): no highlight on the unlit side.
            const I highlight = (nDotL > splat(0.0f)) & (base > splat(0.0f));
            const F s = highlight ? powAny(highlight ? base : splat(1.0f), shininess) : splat(0.0f);
            const F fd = factor * lit, fs = factor * s;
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
        store3(out.emission, uniform ? splat3(uniform->emission) : load3(p.ke));
    }

    // lightPacket.
    [[gnu::always_inline]] void operator()(const core::Light& light, const Lanes3& position, Lanes3& toLight,
                                           float* factor, float* distance) const {
        V3 L;
        F dist;
        store(factor, lightv(light, load3(position), L, dist));
        store3(toLight, L);
        store(distance, dist);
    }

    // powPacket.
    [[gnu::always_inline]] void operator()(const float* base, const float* exponent, float* out) const {
        store(out, powAny(load(base), load(exponent)));
    }

    // packetColour: the sums, then the lanes' (r, g, b, a) written in lane order, four lanes at a
    // time by a 4x4 transpose in registers.
    [[gnu::always_inline]] void operator()(const PacketComponents& c, const int32_t* hit, const glm::vec3& background,
                                           glm::vec4* out) const {
        const V3 e = load3(c.emission), a = load3(c.ambient), d = load3(c.diffuse), s = load3(c.specular);
        const I lit = loadMask(hit) != 0;
        const F r = lit ? e.x + a.x + d.x + s.x : splat(background.x);
        const F g = lit ? e.y + a.y + d.y + s.y : splat(background.y);
        const F b = lit ? e.z + a.z + d.z + s.z : splat(background.z);
        const F alpha = lit ? splat(1.0f) : splat(0.0f);
        using F4 = typename vec::VectorOf<float, 4>::type;
        auto write4 = [](F4 r4, F4 g4, F4 b4, F4 a4, glm::vec4* to) {
            const F4 rg0 = __builtin_shufflevector(r4, g4, 0, 4, 1, 5), ba0 = __builtin_shufflevector(b4, a4, 0, 4, 1, 5);
            const F4 rg1 = __builtin_shufflevector(r4, g4, 2, 6, 3, 7), ba1 = __builtin_shufflevector(b4, a4, 2, 6, 3, 7);
            const F4 px[4] = {__builtin_shufflevector(rg0, ba0, 0, 1, 4, 5), __builtin_shufflevector(rg0, ba0, 2, 3, 6, 7),
                              __builtin_shufflevector(rg1, ba1, 0, 1, 4, 5), __builtin_shufflevector(rg1, ba1, 2, 3, 6, 7)};
            static_assert(sizeof px == 4 * sizeof(glm::vec4));
            std::memcpy(to, px, sizeof px);
        };
        if constexpr (N == 4) {
            write4(r, g, b, alpha, out + o);
        } else {
            auto low = [](F v) { return __builtin_shufflevector(v, v, 0, 1, 2, 3); };
            auto high = [](F v) { return __builtin_shufflevector(v, v, 4, 5, 6, 7); };
            write4(low(r), low(g), low(b), low(alpha), out + o);
            write4(high(r), high(g), high(b), high(alpha), out + o + 4);
        }
    }
};

std::atomic<int> gWidthLimit{0}; // 0: none

int cpuWidth() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2")) return 8;
#endif
    return 4;
}

} // namespace

int packetWidth() {
    static const int cpu = cpuWidth();
    const int limit = gWidthLimit.load(std::memory_order_relaxed);
    return (limit == 4 || limit == 8) && limit < cpu ? limit : cpu; // a build that exists, narrower than the CPU's
}

void limitPacketWidth(int lanes) { gWidthLimit.store(lanes, std::memory_order_relaxed); }

void packetColour(const PacketComponents& c, const int32_t* hit, const glm::vec3& background, glm::vec4* out) {
    vec::runLanes<Shade>(c, hit, background, out);
}

void shadePacket(std::span<const core::Light> lights, core::SpecularModel model, const PacketPoints& p,
                 const int32_t* visible, PacketComponents& out, const core::Material* uniform) {
    vec::runLanes<Shade>(lights, model, p, visible, out, uniform);
}

void lightPacket(const core::Light& light, const Lanes3& position, Lanes3& toLight, float* factor, float* distance) {
    vec::runLanes<Shade>(light, position, toLight, factor, distance);
}

void powPacket(const float* base, const float* exponent, float* out) { vec::runLanes<Shade>(base, exponent, out); }

} // namespace rt
