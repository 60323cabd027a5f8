// The comparator's metrics, masks and highlight analysis on images built in code, against closed
// forms a reader can check by hand.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <tuple>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "cmp/analysis.h"
#include "cmp/compare.h"
#include "cmp/condition.h"
#include "cmp/metrics.h"
#include "core/error.h"

namespace {

cmp::RgbImage constant(int w, int h, float r, float g, float b) {
    cmp::RgbImage im;
    im.width = w;
    im.height = h;
    im.r.assign(size_t(w) * h, r);
    im.g.assign(size_t(w) * h, g);
    im.b.assign(size_t(w) * h, b);
    return im;
}

cmp::RgbImage pattern(int w, int h) {
    cmp::RgbImage im = constant(w, h, 0, 0, 0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y) * w + x;
            im.r[i] = 0.5f + 0.4f * std::sin(0.3f * x) * std::cos(0.2f * y);
            im.g[i] = float((x * 7 + y * 13) % 17) / 16.0f;
            im.b[i] = (x / 4 + y / 4) % 2 ? 0.9f : 0.1f;
        }
    return im;
}

cmp::Metrics all(const cmp::RgbImage& a, const cmp::RgbImage& b, const cmp::Mask& m = {}) {
    return cmp::computeMetrics(a, b, m, cmp::MetricOptions{});
}

// CIE L* of a linear grey (X/Xw = Y/Yw = Z/Zw = g, so a* = b* = 0 and the Hunt adjustment is a no-op).
double lstar(double g) {
    double d = 6.0 / 29.0;
    double f = g > d * d * d ? std::cbrt(g) : g / (3 * d * d) + 4.0 / 29.0;
    return 116 * f - 16;
}

} // namespace

TEST(CmpMetrics, IdenticalImagesAreIdentical) {
    auto a = pattern(40, 30);
    cmp::Metrics m = all(a, a);
    EXPECT_EQ(*m.mae, 0.0);
    EXPECT_EQ(*m.rmse, 0.0);
    EXPECT_TRUE(std::isinf(*m.psnr));
    EXPECT_TRUE(m.identical);
    EXPECT_EQ(*m.maxAbs, 0.0);
    EXPECT_NEAR(*m.ssim, 1.0, 1e-12);
    EXPECT_NEAR(*m.flip, 0.0, 1e-7); // HyAB of equal colours is 0, and 0^(1 - f) = 0 for f < 1
    EXPECT_EQ(m.pixels, 1200u);
}

TEST(CmpMetrics, ConstantOffsetHasClosedForms) {
    auto a = constant(20, 20, 0.2f, 0.4f, 0.6f);
    auto b = constant(20, 20, 0.25f, 0.45f, 0.65f);
    cmp::Metrics m = all(a, b);
    double d = 0.05;
    EXPECT_NEAR(*m.mae, d, 1e-7);
    EXPECT_NEAR(*m.rmse, d, 1e-7);
    EXPECT_NEAR(*m.psnr, 10 * std::log10(1 / (d * d)), 1e-4);
    EXPECT_NEAR(*m.maxAbs, d, 1e-7);
    EXPECT_FALSE(m.identical);
}

TEST(CmpMetrics, HalfThePixelsDifferent) {
    auto a = constant(10, 10, 0.5f, 0.5f, 0.5f);
    auto b = a;
    for (size_t i = 0; i < 50; ++i) b.r[i] = b.g[i] = b.b[i] = 0.7f; // top five rows
    cmp::Metrics m = all(a, b);
    EXPECT_NEAR(*m.mae, 0.1, 1e-7);
    EXPECT_NEAR(*m.rmse, 0.2 / std::sqrt(2.0), 1e-7);
    EXPECT_NEAR(*m.maxAbs, 0.2, 1e-7);
}

TEST(CmpMetrics, SsimOfFlatImagesIsTheLuminanceTerm) {
    // Zero variance everywhere: S = (2 a b + C1) / (a^2 + b^2 + C1), independent of the window.
    double va = 0.3, vb = 0.6, c1 = 1e-4;
    auto a = constant(16, 16, float(va), float(va), float(va));
    auto b = constant(16, 16, float(vb), float(vb), float(vb));
    double expected = (2 * va * vb + c1) / (va * va + vb * vb + c1);
    EXPECT_NEAR(*all(a, b).ssim, expected, 1e-6);
}

TEST(CmpMetrics, SsimIsSymmetricAndBelowOneForNoise) {
    auto a = pattern(32, 24);
    auto b = a;
    for (size_t i = 0; i < b.r.size(); ++i) b.g[i] = std::fmod(b.g[i] + 0.37f * float(i % 5), 1.0f);
    double ab = *all(a, b).ssim, ba = *all(b, a).ssim;
    EXPECT_NEAR(ab, ba, 1e-12);
    EXPECT_LT(ab, 0.99);
}

TEST(CmpMetrics, FlipOfFlatGreysIsTheRedistributedLightnessDifference) {
    // Flat images: the CSF filters keep the colour, edge and point responses are 0, so FLIP per
    // pixel is the redistributed HyAB distance, here |L1* - L2*|, raised to qc = 0.7.
    const double m[3][3] = {{10135552.0 / 24577794, 8788810.0 / 24577794, 4435075.0 / 24577794},
                            {2613072.0 / 12288897, 8788810.0 / 12288897, 887015.0 / 12288897},
                            {1425312.0 / 73733382, 8788810.0 / 73733382, 70074185.0 / 73733382}};
    auto lab = [&](double r, double g, double b, double out[3]) {
        double f[3];
        for (int i = 0; i < 3; ++i) {
            double t = (m[i][0] * r + m[i][1] * g + m[i][2] * b) / (m[i][0] + m[i][1] + m[i][2]);
            double d = 6.0 / 29.0;
            f[i] = t > d * d * d ? std::cbrt(t) : t / (3 * d * d) + 4.0 / 29.0;
        }
        out[0] = 116 * f[1] - 16;
        out[1] = 0.01 * out[0] * 500 * (f[0] - f[1]); // Hunt-adjusted
        out[2] = 0.01 * out[0] * 200 * (f[1] - f[2]);
    };
    double green[3], blue[3];
    lab(0, 1, 0, green);
    lab(0, 0, 1, blue);
    double cmax = std::pow(std::fabs(green[0] - blue[0]) + std::hypot(green[1] - blue[1], green[2] - blue[2]), 0.7);
    for (auto [g1, g2] : {std::pair{0.2, 0.25}, std::pair{0.1, 0.8}, std::pair{0.0, 1.0}}) {
        auto a = constant(48, 40, float(g1), float(g1), float(g1));
        auto b = constant(48, 40, float(g2), float(g2), float(g2));
        double dc = std::pow(std::fabs(lstar(g1) - lstar(g2)), 0.7);
        double pc = 0.4 * cmax;
        double expected = dc < pc ? 0.95 / pc * dc : 0.95 + (dc - pc) / (cmax - pc) * 0.05;
        // 1e-4: on a flat image the float point filter leaves ~1e-8 of rounding, and the feature
        // exponent qf = 0.5 (a square root) lifts it to ~1e-4 in the exponent 1 - deltaF.
        EXPECT_NEAR(*all(a, b).flip, expected, 1e-4) << g1 << " vs " << g2;
    }
}

TEST(CmpMetrics, FlipGrowsWithTheError) {
    auto a = pattern(64, 48);
    auto small = a, large = a;
    for (size_t i = 0; i < a.r.size(); ++i) {
        small.r[i] = std::min(1.0f, a.r[i] + 0.02f);
        large.r[i] = std::min(1.0f, a.r[i] + 0.2f);
    }
    double fs = *all(a, small).flip, fl = *all(a, large).flip;
    EXPECT_GT(fs, 0.0);
    EXPECT_GT(fl, fs);
    EXPECT_LE(fl, 1.0);
}

TEST(CmpMetrics, FlipMapDoesNotDependOnTheThreadCountOrTheTiling) {
    // The FLIP pipeline cuts the image into tiles by the thread count (bands of rows) and into
    // columns of at most 1024 (so 1500 wide makes two); each tile filters its own halo. Any
    // seam or halo error would show as a difference between arenas of 1, 2 and 7 threads.
    auto a = pattern(1500, 97), b = a;
    for (size_t i = 0; i < b.r.size(); ++i) b.b[i] = std::fmod(b.b[i] + 0.013f * float(i % 29), 1.0f);
    std::vector<float> maps[3];
    int threads[3] = {1, 2, 7};
    for (int t = 0; t < 3; ++t) {
        tbb::task_arena arena(threads[t]);
        arena.execute([&] { maps[t] = cmp::flipMap(a, b); });
    }
    for (int t = 1; t < 3; ++t) {
        ASSERT_EQ(maps[t].size(), maps[0].size());
        EXPECT_EQ(std::memcmp(maps[t].data(), maps[0].data(), maps[0].size() * sizeof(float)), 0)
            << threads[t] << " threads";
    }
    // Column tiles: the transposed pair (97 wide, one column tile) gives the transposed map, up to
    // the rounding of filtering in the other order (a seam error would be ~1e-2).
    auto transpose = [](const cmp::RgbImage& im) {
        cmp::RgbImage t = constant(im.height, im.width, 0, 0, 0);
        for (int c = 0; c < 3; ++c)
            for (int y = 0; y < im.height; ++y)
                for (int x = 0; x < im.width; ++x)
                    t.plane(c)[size_t(x) * size_t(im.height) + size_t(y)] = im.plane(c)[size_t(y) * size_t(im.width) + size_t(x)];
        return t;
    };
    std::vector<float> transposed = cmp::flipMap(transpose(a), transpose(b));
    float worst = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x)
            worst = std::max(worst, std::fabs(maps[0][size_t(y) * size_t(a.width) + size_t(x)] -
                                              transposed[size_t(x) * size_t(a.height) + size_t(y)]));
    EXPECT_LT(worst, 1e-3f);
}

TEST(CmpMetrics, EveryMetricIsTheSameBitsWhateverTheThreadCount) {
    // The sums are deterministic reductions: the same splits and joins whichever thread runs what,
    // so the report is the same to the last bit on every run and machine. An ordinary parallel
    // reduction splits by the thread count, which the arenas of 1, 2 and 7 threads change.
    auto a = pattern(700, 500), b = a;
    for (size_t i = 0; i < b.g.size(); ++i) b.g[i] = std::fmod(b.g[i] + 0.37f * float(i % 5), 1.0f);
    cmp::Metrics runs[3];
    int threads[3] = {1, 2, 7};
    for (int t = 0; t < 3; ++t) {
        tbb::task_arena arena(threads[t]);
        arena.execute([&] { runs[t] = all(a, b); });
    }
    for (int t = 1; t < 3; ++t)
        for (cmp::Metric metric : cmp::allMetrics()) {
            std::optional<double> now = runs[t].get(metric), then = runs[0].get(metric);
            ASSERT_TRUE(now && then);
            EXPECT_EQ(std::memcmp(&*now, &*then, sizeof(double)), 0)
                << cmp::toString(metric) << " with " << threads[t] << " threads: " << *now << " vs " << *then;
        }
}

TEST(CmpMetrics, BothStoredFormsOfAnEightBitCodeDecodeAlike) {
    // An 8-bit code k reaches us as k / 255 or, from OpenImageIO, as k * (1 / 255): one ulp apart
    // for a third of the codes. Both are the code: the same decode, so FLIP sees identical images.
    const cmp::SrgbCodes& codes = cmp::srgbCodes();
    int differing = 0;
    for (int k = 0; k < 256; ++k) differing += codes.divided[size_t(k)] != codes.multiplied[size_t(k)];
    EXPECT_GT(differing, 0); // else this test would prove nothing
    cmp::RgbImage divided = constant(64, 1, 0, 0, 0), multiplied = divided;
    for (int x = 0; x < 64; ++x) {
        int k = (x * 97) % 256;
        for (int c = 0; c < 3; ++c) {
            divided.plane(c)[size_t(x)] = codes.divided[size_t((k + 40 * c) % 256)];
            multiplied.plane(c)[size_t(x)] = codes.multiplied[size_t((k + 40 * c) % 256)];
        }
    }
    cmp::RgbImage a = divided, b = multiplied;
    cmp::srgbToLinear(a);
    cmp::srgbToLinear(b);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(a.plane(c), b.plane(c));
    for (int x = 0; x < 64; ++x) EXPECT_EQ(a.r[size_t(x)], cmp::srgbToLinear(divided.r[size_t(x)]));
    std::vector<float> map = cmp::flipMap(divided, multiplied, 0, true, true);
    for (float v : map) EXPECT_EQ(v, 0.0f);
}

TEST(CmpMetrics, FlipAtAHighViewingResolutionHasWideFilters) {
    // 300 pixels per degree: the blue-yellow CSF reaches 41 pixels and the feature filters 37;
    // identical images still give 0, and a small edge difference stays in (0, 1].
    auto a = pattern(200, 150), b = a;
    for (size_t i = 0; i < b.r.size(); ++i) b.r[i] = std::min(1.0f, b.r[i] + 0.05f);
    for (float v : cmp::flipMap(a, a, 300.0)) ASSERT_EQ(v, 0.0f);
    std::vector<float> map = cmp::flipMap(a, b, 300.0);
    double mean = 0;
    for (float v : map) {
        ASSERT_GE(v, 0.0f);
        ASSERT_LE(v, 1.0f);
        mean += v;
    }
    EXPECT_GT(mean / double(map.size()), 0.0);
}

TEST(CmpMetrics, MaskRestrictsThePixels) {
    auto a = constant(10, 10, 0.5f, 0.5f, 0.5f);
    auto b = a;
    for (size_t i = 0; i < 10; ++i) b.r[i] = 1.0f; // row 0 differs
    cmp::Mask mask;
    mask.width = mask.height = 10;
    mask.keep.assign(100, 1);
    for (size_t i = 0; i < 10; ++i) mask.keep[i] = 0;
    cmp::Metrics m = all(a, b, mask);
    EXPECT_EQ(m.pixels, 90u);
    EXPECT_EQ(*m.mae, 0.0);
    EXPECT_TRUE(m.identical);
}

TEST(CmpMasks, CoveredAndInteriorAroundAnObjectEdge) {
    // 8x6 image: object 1 on columns 0..3, object 2 on columns 4..7 in the reference; the test has
    // object 2 start one column early on row 0 (one coverage mismatch).
    int w = 8, h = 6;
    std::vector<uint32_t> ref(size_t(w * h)), test;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) ref[size_t(y * w + x)] = x < 4 ? 1 : 2;
    test = ref;
    test[3] = 2;
    cmp::Mask all = cmp::buildMask(&ref, &test, w, h, cmp::MaskMode::All);
    EXPECT_TRUE(all.keep.empty());
    EXPECT_EQ(all.coverageMismatch, 1u);
    cmp::Mask covered = cmp::buildMask(&ref, &test, w, h, cmp::MaskMode::Covered);
    EXPECT_EQ(covered.count(), size_t(w * h - 1));
    EXPECT_EQ(covered.coverageMismatch, 1u);
    cmp::Mask interior = cmp::buildMask(&ref, &test, w, h, cmp::MaskMode::Interior);
    // Columns 3 and 4 border the change on every row, and the mismatch at (3, 0) also takes (2, 0),
    // (2, 1) whose neighbours in the test change id.
    for (int y = 0; y < h; ++y) {
        EXPECT_EQ(interior.keep[size_t(y * w + 3)], 0) << y;
        EXPECT_EQ(interior.keep[size_t(y * w + 4)], 0) << y;
        EXPECT_EQ(interior.keep[size_t(y * w + 0)], 1) << y;
        EXPECT_EQ(interior.keep[size_t(y * w + 7)], 1) << y;
    }
    EXPECT_EQ(interior.keep[2], 0);
    EXPECT_EQ(interior.keep[size_t(w + 2)], 0);
    EXPECT_EQ(interior.keep[size_t(2 * w + 2)], 1);
    EXPECT_EQ(interior.count(), size_t(w * h - 2 * h - 2));
}

TEST(CmpMasks, WithoutIdsEveryPixelCounts) {
    cmp::Mask m = cmp::buildMask(nullptr, nullptr, 5, 4, cmp::MaskMode::Interior);
    EXPECT_FALSE(m.fromObjectIds);
    EXPECT_EQ(m.count(), 20u);
}

TEST(CmpAnalysis, EightConnectivityJoinsDiagonals) {
    // Two pixels touching at a corner form one component; a third far away forms another.
    std::vector<uint8_t> on(25, 0);
    on[0] = 1;          // (0, 0)
    on[6] = 1;          // (1, 1)
    on[24] = 1;         // (4, 4)
    std::vector<int> labels;
    EXPECT_EQ(cmp::labelComponents(on, 5, 5, labels), 2);
    EXPECT_EQ(labels[0], labels[6]);
    EXPECT_NE(labels[0], labels[24]);
    EXPECT_EQ(labels[1], 0);
}

TEST(CmpAnalysis, HighlightsLossAndMisses) {
    // Reference: two 3x3 highlights of luminance 1 (white) and 0.5, on black. Test: the first kept
    // at half strength (peak 0.5 = half: not missed), the second gone (missed).
    int w = 20, h = 10;
    auto ref = constant(w, h, 0, 0, 0), test = ref;
    auto set = [&](cmp::RgbImage& im, int x0, int y0, float v) {
        for (int y = y0; y < y0 + 3; ++y)
            for (int x = x0; x < x0 + 3; ++x) {
                size_t i = size_t(y) * w + x;
                im.r[i] = im.g[i] = im.b[i] = v;
            }
    };
    set(ref, 2, 2, 1.0f);
    set(ref, 12, 5, 0.5f);
    set(test, 2, 2, 0.5f);
    cmp::LayerAnalysis an = cmp::analyzeLayer(ref, test, cmp::Mask{}, "specular");
    ASSERT_EQ(an.highlights.size(), 2u);
    EXPECT_EQ(an.highlightPixels, 18u);
    EXPECT_NEAR(an.refEnergy, 9 * 1.0 + 9 * 0.5, 1e-5);
    EXPECT_NEAR(an.testEnergy, 9 * 0.5, 1e-5);
    EXPECT_NEAR(an.loss, 1 - 4.5 / 13.5, 1e-6);
    EXPECT_EQ(an.highlightsMissed, 1);
    const cmp::Highlight& first = an.highlights[0]; // largest energy first
    EXPECT_EQ(first.area, 9u);
    EXPECT_NEAR(first.centroidX, 3.5, 1e-9);
    EXPECT_NEAR(first.centroidY, 3.5, 1e-9);
    EXPECT_NEAR(first.refPeak, 1.0, 1e-6);
    EXPECT_NEAR(first.testPeak, 0.5, 1e-6);
    EXPECT_NEAR(first.energyLost, 0.5, 1e-6);
    EXPECT_FALSE(first.missed);
    EXPECT_TRUE(an.highlights[1].missed);
    EXPECT_NEAR(an.highlights[1].energyLost, 1.0, 1e-6);
    EXPECT_NEAR(an.lostEnergy[size_t(3 * w + 3)], 0.5, 1e-6);
    EXPECT_NEAR(an.lostEnergy[size_t(6 * w + 13)], 0.5, 1e-6);
    EXPECT_EQ(an.lostEnergy[0], 0.0f);
}

TEST(CmpAnalysis, HighlightsCountTheVerticesInsideThem) {
    // Two 3x3 highlights at x 2..4, y 2..4 and x 12..14, y 5..7. Vertices: 2 + 1 inside the first,
    // 5 at (0, 0) and 7 at (5, 3), just right of the first (outside both), none in the second.
    int w = 20, h = 10;
    auto ref = constant(w, h, 0, 0, 0), test = ref;
    for (auto [x0, y0, v] : {std::tuple{2, 2, 1.0f}, std::tuple{12, 5, 0.5f}})
        for (int y = y0; y < y0 + 3; ++y)
            for (int x = x0; x < x0 + 3; ++x) ref.r[size_t(y * w + x)] = ref.g[size_t(y * w + x)] = ref.b[size_t(y * w + x)] = v;
    cmp::AnalysisOptions opt;
    opt.vertexCounts.assign(size_t(w * h), 0);
    opt.vertexCounts[size_t(3 * w + 3)] = 2;
    opt.vertexCounts[size_t(4 * w + 2)] = 1;
    opt.vertexCounts[0] = 5;
    opt.vertexCounts[size_t(3 * w + 5)] = 7;
    cmp::LayerAnalysis an = cmp::analyzeLayer(ref, test, cmp::Mask{}, "specular", opt);
    ASSERT_EQ(an.highlights.size(), 2u);
    EXPECT_EQ(an.highlights[0].vertices, 3);
    EXPECT_EQ(an.highlights[1].vertices, 0);
    // Without counts the number is unknown, not 0.
    cmp::LayerAnalysis unknown = cmp::analyzeLayer(ref, test, cmp::Mask{}, "specular");
    ASSERT_EQ(unknown.highlights.size(), 2u);
    EXPECT_EQ(unknown.highlights[0].vertices, -1);
    EXPECT_EQ(unknown.highlights[1].vertices, -1);
}

TEST(CmpAnalysis, ThresholdSelectsHighlightPixels) {
    auto ref = constant(10, 1, 0, 0, 0), test = ref;
    for (int x = 0; x < 10; ++x) ref.r[size_t(x)] = ref.g[size_t(x)] = ref.b[size_t(x)] = float(x) / 9.0f;
    cmp::AnalysisOptions opt;
    opt.threshold = 0.5; // luminance >= 0.5: x = 5..9
    cmp::LayerAnalysis an = cmp::analyzeLayer(ref, test, cmp::Mask{}, "diffuse", opt);
    EXPECT_EQ(an.highlightPixels, 5u);
    ASSERT_EQ(an.highlights.size(), 1u);
    EXPECT_NEAR(an.loss, 1.0, 1e-9);
}

TEST(CmpReport, JsonWritesInfinitePsnrAsNullWithIdentical) {
    core::Image im;
    im.width = 12;
    im.height = 12;
    im.channels = {"R", "G", "B"};
    im.pixels.assign(12 * 12 * 3, 0.25f);
    cmp::Report rep = cmp::compareImages(im, im, "a.exr", "b.exr", cmp::CompareOptions{});
    std::string json = cmp::toJson(rep);
    EXPECT_NE(json.find("\"psnr\": null"), std::string::npos) << json;
    EXPECT_NE(json.find("\"identical\": true"), std::string::npos) << json;
    EXPECT_NE(json.find("\"mask\": \"all\""), std::string::npos);
    cmp::Judgement pass = cmp::judge(rep, {cmp::parseCondition("mae > 0", true, "--fail-on")});
    std::string text = cmp::summary(rep, &pass);
    EXPECT_EQ(text.substr(text.size() - 5), "PASS\n");
    cmp::Judgement none = cmp::judge(rep, {});
    text = cmp::summary(rep, &none);
    EXPECT_NE(text.find("\nNOT JUDGED"), std::string::npos) << text;
}

namespace {
// The old --metric M --fail X --warn Y, as the conditions they stand for.
cmp::Verdict judge(const cmp::Report& rep, cmp::Metric m, std::optional<double> fail, std::optional<double> warn) {
    std::vector<cmp::Condition> cs;
    if (fail) cs.push_back(cmp::thresholdCondition(m, *fail, true));
    if (warn) cs.push_back(cmp::thresholdCondition(m, *warn, false));
    return cmp::judge(rep, cs).verdict;
}
} // namespace

TEST(CmpReport, JudgeTreatsPsnrAndSsimAsHigherIsBetter) {
    cmp::Report rep;
    rep.metrics.pixels = 100; // an empty mask would make every metric NaN
    rep.metrics.psnr = 30;
    rep.metrics.flip = 0.2;
    EXPECT_EQ(judge(rep, cmp::Metric::Psnr, std::nullopt, std::nullopt), cmp::Verdict::None);
    EXPECT_EQ(judge(rep, cmp::Metric::Psnr, 35.0, 40.0), cmp::Verdict::Fail);
    EXPECT_EQ(judge(rep, cmp::Metric::Psnr, 25.0, 35.0), cmp::Verdict::Warn);
    EXPECT_EQ(judge(rep, cmp::Metric::Psnr, 25.0, 28.0), cmp::Verdict::Pass);
    EXPECT_EQ(judge(rep, cmp::Metric::Flip, 0.1, std::nullopt), cmp::Verdict::Fail);
    EXPECT_EQ(judge(rep, cmp::Metric::Flip, 0.3, 0.1), cmp::Verdict::Warn);
    EXPECT_THROW(judge(rep, cmp::Metric::Ssim, 0.9, std::nullopt), core::Error);
}

TEST(CmpReport, SizeMismatchAndMissingLayerAreBadInput) {
    core::Image a, b;
    a.width = 4;
    a.height = 4;
    a.channels = {"R", "G", "B"};
    a.pixels.assign(48, 0.0f);
    b = a;
    b.width = 2;
    b.pixels.assign(24, 0.0f);
    try {
        cmp::compareImages(a, b, "ref.exr", "test.exr", {});
        FAIL() << "no error";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("ref.exr"), std::string::npos);
        EXPECT_NE(std::string(e.what()).find("test.exr"), std::string::npos);
    }
    cmp::CompareOptions opt;
    opt.layer = "specular";
    EXPECT_THROW(cmp::compareImages(a, a, "ref.exr", "test.exr", opt), core::Error);
}

TEST(CmpReport, SrgbAgainstLinearIsDecodedAndNoted) {
    core::Image lin, srgb;
    lin.width = srgb.width = 12;
    lin.height = srgb.height = 12;
    lin.channels = srgb.channels = {"R", "G", "B"};
    lin.pixels.assign(12 * 12 * 3, float(std::pow((128.0 / 255.0 + 0.055) / 1.055, 2.4))); // sRGB 128 decoded
    srgb.pixels.assign(12 * 12 * 3, 128.0f / 255.0f);
    srgb.linear = false;
    cmp::Report rep = cmp::compareImages(lin, srgb, "ref.exr", "test.png", {});
    EXPECT_LT(*rep.metrics.maxAbs, 1e-5);
    ASSERT_FALSE(rep.notes.empty());
    EXPECT_NE(rep.notes[0].find("test.png is 8-bit sRGB"), std::string::npos) << rep.notes[0];
}

// ---- issue 12: NaN and inf are counted, and make NaN every metric that reads them.
TEST(CmpMetrics, NonFiniteValuesAreCountedInTheMaskAndPoisonEveryMetric) {
    const int w = 16, h = 16;
    cmp::RgbImage ref, test;
    for (cmp::RgbImage* im : {&ref, &test}) {
        im->width = w;
        im->height = h;
        for (int c = 0; c < 3; ++c) im->plane(c).assign(size_t(w) * h, 0.25f);
    }
    for (int c = 0; c < 3; ++c) test.plane(c).assign(size_t(w) * h, 0.5f); // |d| = 0.25 everywhere
    ref.g[17] = std::nanf("");                                              // pixel (1, 1)
    test.b[200] = std::numeric_limits<float>::infinity();                   // pixel (8, 12)
    test.r[201] = -std::numeric_limits<float>::infinity();                  // pixel (9, 12)
    cmp::Mask all;
    all.width = w;
    all.height = h;
    cmp::Metrics m = cmp::computeMetrics(ref, test, all, {});
    EXPECT_EQ(m.refNan, 1u);
    EXPECT_EQ(m.refInf, 0u);
    EXPECT_EQ(m.testNan, 0u);
    EXPECT_EQ(m.testInf, 2u);
    for (cmp::Metric metric : cmp::allMetrics()) {
        ASSERT_TRUE(m.get(metric)) << cmp::toString(metric);
        EXPECT_TRUE(std::isnan(*m.get(metric))) << cmp::toString(metric);
    }
    // A NaN fails both kinds of threshold.
    cmp::Report rep;
    rep.metrics = m;
    EXPECT_EQ(judge(rep, cmp::Metric::MaxAbs, 1e30, std::nullopt), cmp::Verdict::Fail);
    EXPECT_EQ(judge(rep, cmp::Metric::Psnr, -1e30, std::nullopt), cmp::Verdict::Fail);
    // The three pixels masked out: still counted (the whole image), the per-pixel metrics get their
    // closed-form values back, and ssim and flip, whose filters read every pixel, stay NaN.
    cmp::Mask some = all;
    some.keep.assign(size_t(w) * h, 1);
    some.keep[17] = some.keep[200] = some.keep[201] = 0;
    cmp::Metrics masked = cmp::computeMetrics(ref, test, some, {});
    EXPECT_EQ(masked.nonFinite(), 3u);
    EXPECT_EQ(masked.pixels, size_t(w) * h - 3);
    EXPECT_DOUBLE_EQ(*masked.mae, 0.25);
    EXPECT_DOUBLE_EQ(*masked.maxAbs, 0.25);
    EXPECT_DOUBLE_EQ(*masked.rmse, 0.25);
    EXPECT_TRUE(std::isnan(*masked.ssim));
    EXPECT_TRUE(std::isnan(*masked.flip));
}

// The normal layer is stored as normal.X/Y/Z: --layer normal compares its three components (it was
// refused as "no layer"), and a two-channel layer (uv.U/V) is refused naming its channels.
TEST(CmpLayers, VectorLayerIsComparedAsItsThreeComponents) {
    core::Image img;
    img.width = 2;
    img.height = 1;
    img.channels = {"R", "G", "B", "normal.X", "normal.Y", "normal.Z", "uv.U", "uv.V"};
    img.pixels = {0, 0, 0, 0.1f, 0.2f, 0.3f, 0.5f, 0.6f, //
                  0, 0, 0, -1.f, 0.f, 1.f, 0.7f, 0.8f};
    ASSERT_TRUE(cmp::hasLayer(img, "normal"));
    cmp::RgbImage n = cmp::extractRgb(img, "normal", "img");
    EXPECT_FLOAT_EQ(n.r[0], 0.1f);
    EXPECT_FLOAT_EQ(n.g[0], 0.2f);
    EXPECT_FLOAT_EQ(n.b[1], 1.f);
    std::vector<int> used = cmp::channelsUsed(img.channels, "normal");
    EXPECT_NE(std::find(used.begin(), used.end(), 5), used.end());
    EXPECT_FALSE(cmp::hasLayer(img, "uv"));
    EXPECT_NE(cmp::layerProblem(img, "uv").find("uv.U, uv.V"), std::string::npos) << cmp::layerProblem(img, "uv");
    used = cmp::channelsUsed(img.channels, "uv");
    EXPECT_NE(std::find(used.begin(), used.end(), 6), used.end()); // read, so the problem can be told
}
