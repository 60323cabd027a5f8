// The comparator's parts, each on its own, on a 1920x1080 pair held in memory: the four pointwise
// metrics (one pass), SSIM, FLIP, the channel extraction and the sRGB decode, so the whole-process
// times of bench/cmp_vs_idiff.sh can be split by metric.
//   build-*/bench/cmp_metrics_bench   (docs/performance.md, "Comparator")
// The pair is made here, not read: a smooth shaded-looking gradient with sharp highlights as the
// reference, and the test with the highlights spread and dimmed (what Gouraud does) plus a little
// deterministic noise, so SSIM and FLIP see real structure and every branch of FLIP is taken.
// "Time" is wall-clock; "CPU" is the whole process's CPU time (every TBB worker), the figure that
// stays meaningful when other jobs share the cores.
#include <cmath>
#include <cstdint>

#include <benchmark/benchmark.h>

#include "cmp/metrics.h"

namespace {

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;

// Integer hash -> [0, 1): reproducible noise without a random-number engine.
float hash01(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return float(x >> 8) * (1.0f / 16777216.0f);
}

struct Pair {
    cmp::RgbImage ref, test;
};

const Pair& benchPair() {
    static const Pair pair = [] {
        Pair p;
        for (cmp::RgbImage* im : {&p.ref, &p.test}) {
            im->width = kWidth;
            im->height = kHeight;
            for (int c = 0; c < 3; ++c) im->plane(c).resize(size_t(kWidth) * kHeight);
        }
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x) {
                size_t i = size_t(y) * kWidth + x;
                float u = float(x) / kWidth, v = float(y) / kHeight;
                float base = 0.15f + 0.6f * u * (1.0f - 0.5f * v);
                // Twelve highlights on a grid: narrow in the reference, wide and dim in the test.
                float hx = std::fmod(u * 4.0f, 1.0f) - 0.5f, hy = std::fmod(v * 3.0f, 1.0f) - 0.5f;
                float d2 = hx * hx + hy * hy;
                float sharp = std::exp(-d2 * 400.0f), soft = 0.6f * std::exp(-d2 * 60.0f);
                float noise = 0.01f * (hash01(uint32_t(i)) - 0.5f);
                float tint[3] = {1.0f, 0.8f, 0.6f};
                for (int c = 0; c < 3; ++c) {
                    p.ref.plane(c)[i] = std::fmin(1.0f, base * tint[c] + sharp);
                    p.test.plane(c)[i] = std::fmin(1.0f, std::fmax(0.0f, base * tint[c] + soft + noise));
                }
            }
        return p;
    }();
    return pair;
}

// One metric (or a set) through the same entry point the command uses, over every pixel.
void runMetrics(benchmark::State& state, std::vector<cmp::Metric> metrics) {
    const Pair& p = benchPair();
    cmp::Mask all;
    cmp::MetricOptions options;
    options.metrics = std::move(metrics);
    for (auto _ : state) {
        cmp::Metrics m = cmp::computeMetrics(p.ref, p.test, all, options);
        benchmark::DoNotOptimize(m);
    }
    state.SetItemsProcessed(state.iterations() * int64_t(kWidth) * kHeight);
}

void BM_Pointwise(benchmark::State& state) {
    runMetrics(state, {cmp::Metric::Mae, cmp::Metric::Rmse, cmp::Metric::Psnr, cmp::Metric::MaxAbs});
}
void BM_Ssim(benchmark::State& state) { runMetrics(state, {cmp::Metric::Ssim}); }
void BM_Flip(benchmark::State& state) { runMetrics(state, {cmp::Metric::Flip}); }
void BM_AllSix(benchmark::State& state) { runMetrics(state, cmp::allMetrics()); }

// The preparation compare does before the metrics: interleaved channels -> RGB planes, and the
// sRGB decode applied to an 8-bit input compared against a float one.
void BM_ExtractRgb(benchmark::State& state) {
    const Pair& p = benchPair();
    core::Image image;
    image.width = kWidth;
    image.height = kHeight;
    image.channels = {"R", "G", "B", "A"};
    image.pixels.resize(size_t(kWidth) * kHeight * 4);
    for (size_t i = 0; i < p.ref.pixelCount(); ++i)
        for (int c = 0; c < 3; ++c) image.pixels[i * 4 + size_t(c)] = p.ref.plane(c)[i];
    for (auto _ : state) {
        cmp::RgbImage rgb = cmp::extractRgb(image, "", "bench");
        benchmark::DoNotOptimize(rgb.r.data());
    }
}

void BM_SrgbDecode(benchmark::State& state) {
    cmp::RgbImage codes = benchPair().ref;
    for (int c = 0; c < 3; ++c)
        for (float& v : codes.plane(c)) v = std::nearbyint(v * 255.0f) / 255.0f; // 8-bit values
    for (auto _ : state) {
        state.PauseTiming();
        cmp::RgbImage im = codes;
        state.ResumeTiming();
        cmp::srgbToLinear(im);
        benchmark::DoNotOptimize(im.r.data());
    }
}

} // namespace

BENCHMARK(BM_Pointwise)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_Ssim)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_Flip)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_AllSix)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_ExtractRgb)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();
BENCHMARK(BM_SrgbDecode)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

BENCHMARK_MAIN();
