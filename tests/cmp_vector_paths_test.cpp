// SSIM and FLIP give the same bits whichever vector path runs: the clone the CPU picks (AVX-512
// or AVX2, through target_clones) against the same sources built for the x86-64 baseline alone
// (SSE2; compare_baseline, reached through cmp_vector_paths_bridge.cpp). Odd sizes, so the rows'
// padding to whole vector blocks is exercised, and an 8-bit pair for the sRGB table path.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "cmp/metrics.h"
#include "cmp_vector_paths.h"

namespace {

vector_paths::Planes pattern(int w, int h, float shift) {
    vector_paths::Planes p;
    p.width = w;
    p.height = h;
    for (auto* v : {&p.r, &p.g, &p.b}) v->resize(size_t(w) * size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y) * size_t(w) + size_t(x);
            p.r[i] = 0.5f + 0.45f * std::sin(0.11f * float(x) + shift) * std::cos(0.07f * float(y));
            p.g[i] = float((x * 7 + y * 13) % 17) / 16.0f;
            p.b[i] = ((x / 5 + y / 3) % 2 ? 0.85f : 0.1f) + 0.1f * shift;
        }
    return p;
}

// The same values stored as 8-bit codes k * (1 / 255), as OpenImageIO reads a PNG.
vector_paths::Planes quantized(vector_paths::Planes p) {
    for (auto* v : {&p.r, &p.g, &p.b})
        for (float& x : *v) x = std::round(std::fmin(std::fmax(x, 0.0f), 1.0f) * 255.0f) * (1.0f / 255.0f);
    return p;
}

cmp::RgbImage toRgb(const vector_paths::Planes& p) { return vector_paths::toRgb<cmp::RgbImage>(p); }

bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

} // namespace

TEST(CmpVectorPaths, FlipMapsAreTheSameBitsOnTheBaselineAndTheCpusClone) {
    auto a = pattern(1037, 133, 0.0f), b = pattern(1037, 133, 0.3f);
    EXPECT_TRUE(sameBits(cmp::flipMap(toRgb(a), toRgb(b)), vector_paths::baselineFlipMap(a, b, false)));
    auto qa = quantized(a), qb = quantized(b);
    EXPECT_TRUE(sameBits(cmp::flipMap(toRgb(qa), toRgb(qb), 0, true, true), vector_paths::baselineFlipMap(qa, qb, true)));
}

TEST(CmpVectorPaths, SsimMapsAreTheSameBitsOnTheBaselineAndTheCpusClone) {
    auto a = pattern(301, 77, 0.0f), b = pattern(301, 77, 0.2f);
    std::vector<float> map;
    cmp::ssimChannel(a.r, b.r, a.width, a.height, cmp::Mask{}, &map);
    EXPECT_TRUE(sameBits(map, vector_paths::baselineSsimMap(a.r, b.r, a.width, a.height)));
}

TEST(CmpVectorPaths, EveryMetricIsTheSameBitsOnBothPaths) {
    auto a = pattern(211, 97, 0.0f), b = pattern(211, 97, 0.1f);
    cmp::Metrics m = cmp::computeMetrics(toRgb(a), toRgb(b), cmp::Mask{}, cmp::MetricOptions{});
    std::vector<double> baseline = vector_paths::baselineMetrics(a, b);
    ASSERT_EQ(baseline.size(), cmp::allMetrics().size());
    for (size_t i = 0; i < baseline.size(); ++i) {
        double here = m.get(cmp::allMetrics()[i]).value_or(-1.0);
        EXPECT_EQ(std::memcmp(&here, &baseline[i], sizeof(double)), 0)
            << cmp::toString(cmp::allMetrics()[i]) << ": " << here << " vs " << baseline[i];
    }
}
