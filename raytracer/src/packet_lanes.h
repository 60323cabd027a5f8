#pragma once
// The lane vectors of the packet kernels (packet_shade.cpp, packet_hits.cpp, analytic_packet.cpp):
// a packet's 16 lanes as 2 vectors of 8 floats (4 doubles) on a CPU with AVX2, or as 4 vectors of 4
// floats (2 doubles) with the x86-64 baseline's SSE2; one build of each kernel per width, picked by
// rt::packetWidth() at run time (runLanes).
//
// Why not one 16-float vector for every CPU (GCC's target_clones of one source, as before): GCC 12
// lowers the comparisons and selects of a vector wider than the target's to scalar code, lane by
// lane with branches, and it lowered every clone of a target_clones function for the baseline
// target, so that even the AVX2 and AVX-512 builds ran them one lane at a time. Built for AVX-512
// (with its VL, DQ and BW extensions), the 16-float and 8-double kernels still held hundreds of
// scalar comparisons; the 8-float ones held none. So a CPU with AVX-512 runs the AVX2 build.
// Included only by files built with -fno-math-errno (sqrtv vectorizes) and -Wno-psabi.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "rt/packet_shade.h"

namespace rt::vec {

template <class To, class From>
[[gnu::always_inline]] inline To bits(From v) {
    static_assert(sizeof(To) == sizeof(From));
    To r;
    std::memcpy(&r, &v, sizeof r);
    return r;
}

// The vector of N values of T (float, double, or int32 and int64 for masks: -1 true, 0 false per
// lane). A trait of its own: GCC checks a template's body that declares a dependent vector_size
// typedef as if it were the scalar.
template <class T, int N>
struct VectorOf {
    typedef T type __attribute__((vector_size(N * sizeof(T))));
};

// N lanes (4 or 8) of a packet, from lane `o` on: the vector types, and loads and stores of the
// packet's structure-of-arrays lanes at o.
template <int N>
struct Lanes {
    static_assert(kLanes % N == 0);
    using F = typename VectorOf<float, N>::type;
    using I = typename VectorOf<int32_t, N>::type;
    static_assert(sizeof(F) == N * sizeof(float) && sizeof(I) == N * sizeof(int32_t));
    struct V3 {
        F x, y, z;
    };
    int o = 0; // the first lane

    [[gnu::always_inline]] F load(const float* p) const {
        F v;
        std::memcpy(&v, p + o, sizeof v);
        return v;
    }
    [[gnu::always_inline]] I loadMask(const int32_t* p) const {
        I v;
        std::memcpy(&v, p + o, sizeof v);
        return v;
    }
    [[gnu::always_inline]] void store(float* p, F v) const { std::memcpy(p + o, &v, sizeof v); }
    [[gnu::always_inline]] void storeMask(int32_t* p, I v) const { std::memcpy(p + o, &v, sizeof v); }
    [[gnu::always_inline]] V3 load3(const Lanes3& l) const { return {load(l.x), load(l.y), load(l.z)}; }
    [[gnu::always_inline]] void store3(Lanes3& l, const V3& v) const {
        store(l.x, v.x);
        store(l.y, v.y);
        store(l.z, v.z);
    }
    [[gnu::always_inline]] static F splat(float s) { return F{} + s; }
    [[gnu::always_inline]] static I splatMask(int32_t s) { return I{} + s; }
    [[gnu::always_inline]] static F sqrtv(F v) { // lane by lane: the vectorizer makes it one sqrtps
        F r;
        for (int i = 0; i < N; ++i) r[i] = std::sqrt(v[i]);
        return r;
    }
    [[gnu::always_inline]] static F dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
    // Lanes of `a` where `mask` is set (-1), else lanes of `b`.
    [[gnu::always_inline]] static V3 select(I mask, const V3& a, const V3& b) {
        return {mask ? a.x : b.x, mask ? a.y : b.y, mask ? a.z : b.z};
    }
    // The bitwise OR and AND of the N lanes, by halving in registers.
    template <class Op>
    [[gnu::always_inline]] static int32_t reduce(I v, Op op) {
        typename VectorOf<int32_t, 4>::type b;
        if constexpr (N == 8) {
            b = op(__builtin_shufflevector(v, v, 0, 1, 2, 3), __builtin_shufflevector(v, v, 4, 5, 6, 7));
        } else {
            b = v;
        }
        b = op(b, __builtin_shufflevector(b, b, 2, 3, 0, 1));
        b = op(b, __builtin_shufflevector(b, b, 1, 0, 3, 2));
        return b[0];
    }
    [[gnu::always_inline]] static int32_t orLanes(I v) {
        return reduce(v, [](auto x, auto y) { return x | y; });
    }
    [[gnu::always_inline]] static int32_t andLanes(I v) {
        return reduce(v, [](auto x, auto y) { return x & y; });
    }
    // The sum, the least and the greatest of the N lanes.
    [[gnu::always_inline]] static int32_t sumLanes(I v) {
        return reduce(v, [](auto x, auto y) { return x + y; });
    }
    [[gnu::always_inline]] static int32_t minLanes(I v) {
        return reduce(v, [](auto x, auto y) { return x < y ? x : y; });
    }
    [[gnu::always_inline]] static int32_t maxLanes(I v) {
        return reduce(v, [](auto x, auto y) { return x > y ? x : y; });
    }
};

// The names of Lanes<N> in a kernel derived from it (a dependent base's members are not found
// unqualified).
#define SD_LANES_NAMES(N)                                                                                        \
    using Base = vec::Lanes<N>;                                                                                  \
    using typename Base::F;                                                                                      \
    using typename Base::I;                                                                                      \
    using typename Base::V3;                                                                                     \
    using Base::o, Base::load, Base::loadMask, Base::store, Base::storeMask, Base::load3, Base::store3,           \
        Base::splat, Base::splatMask, Base::sqrtv, Base::dot, Base::select, Base::orLanes, Base::andLanes,     \
        Base::sumLanes, Base::minLanes, Base::maxLanes

// Runs Kernel<N>{{o}}(args...) over the packet's lanes (o = 0, N, 2N ...) with N the width that
// rt::packetWidth() gives, each width in a function built for its instruction set (the kernel's
// operator() is always_inline, so it is compiled there).
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
template <template <int> class Kernel, class... Args>
[[gnu::target("avx2")]] void runWidth8(Args&&... args) {
    for (int o = 0; o < kLanes; o += 8) Kernel<8>{{o}}(args...);
}
#endif
template <template <int> class Kernel, class... Args>
void runWidth4(Args&&... args) {
    for (int o = 0; o < kLanes; o += 4) Kernel<4>{{o}}(args...);
}
template <template <int> class Kernel, class... Args>
void runLanes(Args&&... args) {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
    if (packetWidth() == 8) return runWidth8<Kernel>(args...);
#endif
    runWidth4<Kernel>(args...);
}

} // namespace rt::vec
