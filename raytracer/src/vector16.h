#pragma once
// The 16-lane generic vectors of the packet kernels (packet_shade.cpp, packet_hits.cpp): float and
// int lanes, loads and stores of the structure-of-arrays lanes, and the few operations GCC's vector
// extension does not spell. Included only by files built with -fno-math-errno (sqrtv vectorizes).
#include <cmath>
#include <cstdint>
#include <cstring>

#include "rt/packet_shade.h"

namespace rt::vec {

using F16 = float __attribute__((vector_size(64)));
using I16 = int32_t __attribute__((vector_size(64)));
static_assert(sizeof(F16) == kLanes * sizeof(float));

[[gnu::always_inline]] inline F16 load(const float* p) {
    F16 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
[[gnu::always_inline]] inline void store(float* p, F16 v) { std::memcpy(p, &v, sizeof v); }
[[gnu::always_inline]] inline F16 splat(float s) { return F16{} + s; }
[[gnu::always_inline]] inline F16 sqrtv(F16 v) { // lane by lane: the vectorizer makes it one sqrtps
    F16 r;
    for (int i = 0; i < kLanes; ++i) r[i] = std::sqrt(v[i]);
    return r;
}
template <class To, class From>
[[gnu::always_inline]] inline To bits(From v) {
    To r;
    std::memcpy(&r, &v, sizeof r);
    return r;
}

struct V3 {
    F16 x, y, z;
};
[[gnu::always_inline]] inline V3 load3(const Lanes3& l) { return {load(l.x), load(l.y), load(l.z)}; }
[[gnu::always_inline]] inline void store3(Lanes3& l, const V3& v) {
    store(l.x, v.x);
    store(l.y, v.y);
    store(l.z, v.z);
}
[[gnu::always_inline]] inline F16 dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Lanes of `a` where `mask` is set (-1), else lanes of `b`.
[[gnu::always_inline]] inline V3 select(I16 mask, const V3& a, const V3& b) {
    return {mask ? a.x : b.x, mask ? a.y : b.y, mask ? a.z : b.z};
}
[[gnu::always_inline]] inline I16 loadMask(const int32_t* p) {
    I16 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

} // namespace rt::vec
