// Verdict conditions (cmp/condition.h): every form parsed, both directions judged, NaN fails, the
// empty mask and no condition; the pixel-error statistics in closed form.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cmp/compare.h"
#include "cmp/condition.h"
#include "core/error.h"
#include "test_support.h"

namespace {

// A w x h RGB image whose pixel i has the value v(i) in every channel.
template <class F> core::Image image(int w, int h, F v) {
    core::Image im;
    im.width = w;
    im.height = h;
    im.channels = {"R", "G", "B"};
    im.pixels.resize(size_t(w) * size_t(h) * 3);
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i)
        for (int c = 0; c < 3; ++c) im.pixels[i * 3 + size_t(c)] = v(i, c);
    return im;
}

cmp::Verdict verdict(const cmp::Report& rep, const std::vector<std::string>& fail, const std::vector<std::string>& warn = {}) {
    std::vector<cmp::Condition> cs;
    for (const std::string& e : fail) cs.push_back(cmp::parseCondition(e, true, "--fail-on"));
    for (const std::string& e : warn) cs.push_back(cmp::parseCondition(e, false, "--warn-on"));
    return cmp::judge(rep, cs).verdict;
}

std::string errorOf(const std::string& text) {
    return testutil::usageErrorOf([&] { cmp::parseCondition(text, true, "--fail-on"); });
}

} // namespace

TEST(CmpCondition, ParsesEveryOperatorAndForm) {
    cmp::Condition c = cmp::parseCondition("  mae>0.01 ", true, "--fail-on");
    EXPECT_EQ(c.metric, "mae");
    EXPECT_EQ(c.op, cmp::ConditionOp::Greater);
    EXPECT_DOUBLE_EQ(c.limit, 0.01);
    EXPECT_EQ(c.text, "mae>0.01");
    EXPECT_EQ(cmp::parseCondition("psnr >= 40", true, "x").op, cmp::ConditionOp::GreaterEqual);
    EXPECT_EQ(cmp::parseCondition("ssim < 0.99", true, "x").op, cmp::ConditionOp::Less);
    EXPECT_EQ(cmp::parseCondition("flip <= 1e-3", false, "x").op, cmp::ConditionOp::LessEqual);
    cmp::Condition over = cmp::parseCondition("over(0.05) > 0.001", true, "x");
    EXPECT_EQ(over.metric, "over");
    EXPECT_DOUBLE_EQ(over.argument, 0.05);
    EXPECT_EQ(over.name(), "over(0.05)");
    for (const char* m : {"p99", "p999", "hdr_flip", "specular_loss", "diffuse_loss", "highlights_missed",
                          "coverage_mismatch", "coverage_interior", "max_abs"})
        EXPECT_EQ(cmp::parseCondition(std::string(m) + " > 1", true, "x").metric, m);
}

TEST(CmpCondition, BadExpressionsNameTheOptionAndTheText) {
    EXPECT_NE(errorOf("mae 0.01").find("--fail-on 'mae 0.01': no operator"), std::string::npos);
    EXPECT_NE(errorOf("specular > 0.5").find("unknown metric 'specular'"), std::string::npos);
    EXPECT_NE(errorOf("mae > nan").find("not a finite number"), std::string::npos);
    EXPECT_NE(errorOf("mae > inf").find("not a finite number"), std::string::npos);
    EXPECT_NE(errorOf("mae > 0.1x").find("not a finite number"), std::string::npos);
    EXPECT_NE(errorOf("mae > 1 > 2").find("more than one operator"), std::string::npos);
    EXPECT_NE(errorOf("> 1").find("no metric"), std::string::npos);
    EXPECT_NE(errorOf("over(-1) > 0").find("T must be"), std::string::npos);
    EXPECT_NE(errorOf("over(x) > 0").find("T must be"), std::string::npos);
    EXPECT_NE(errorOf("mae = 1").find("no operator"), std::string::npos);
}

TEST(CmpCondition, BothDirectionsNoConditionAndWarn) {
    // Every pixel 0.25 against 0.5: mae = max_abs = 0.25, psnr = 20 log10(1 / 0.25) = 12.04 dB.
    core::Image a = image(16, 16, [](size_t, int) { return 0.25f; }), b = image(16, 16, [](size_t, int) { return 0.5f; });
    cmp::Report rep = cmp::compareImages(a, b, "a", "b", {});
    EXPECT_EQ(verdict(rep, {}), cmp::Verdict::None);
    EXPECT_STREQ(cmp::toString(cmp::Verdict::None), "NOT JUDGED");
    EXPECT_EQ(verdict(rep, {"mae > 0.2"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"mae > 0.3"}), cmp::Verdict::Pass);
    EXPECT_EQ(verdict(rep, {"mae >= 0.25"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"mae > 0.25"}), cmp::Verdict::Pass);
    EXPECT_EQ(verdict(rep, {"psnr < 13"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"psnr < 12"}), cmp::Verdict::Pass);
    EXPECT_EQ(verdict(rep, {"psnr <= 12.041199826559248"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"mae > 0.3"}, {"max_abs > 0.2"}), cmp::Verdict::Warn);
    EXPECT_EQ(verdict(rep, {"mae > 0.2"}, {"max_abs > 0.2"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {}, {"max_abs > 0.3"}), cmp::Verdict::Pass);
    // Every pixel errs by 0.25: over(0.2) is 1, over(0.25) is 0 (strictly above), percentiles 0.25.
    EXPECT_EQ(verdict(rep, {"over(0.2) < 1"}), cmp::Verdict::Pass);
    EXPECT_EQ(verdict(rep, {"over(0.25) > 0"}), cmp::Verdict::Pass);
    EXPECT_DOUBLE_EQ(rep.pixelErrors.percentile(99), 0.25);
    // The old --metric/--fail/--warn are these conditions (lower is worse for psnr and ssim).
    EXPECT_EQ(cmp::thresholdCondition(cmp::Metric::Psnr, 40, true).text, "psnr < 40");
    EXPECT_EQ(cmp::thresholdCondition(cmp::Metric::Mae, 0.5, false).text, "mae > 0.5");
    EXPECT_EQ(cmp::judge(rep, {cmp::thresholdCondition(cmp::Metric::Psnr, 40, true)}).verdict, cmp::Verdict::Fail);
}

TEST(CmpCondition, NanFailsAndEmptyMaskIsNan) {
    core::Image a = image(16, 16, [](size_t, int) { return 0.25f; });
    core::Image b = image(16, 16, [](size_t i, int c) { return i == 17 && c == 1 ? std::nanf("") : 0.25f; });
    cmp::Report rep = cmp::compareImages(a, b, "a", "b", {});
    EXPECT_EQ(rep.pixelErrors.nanPixels, 1u);
    EXPECT_TRUE(std::isnan(rep.pixelErrors.percentile(99)));
    // A NaN fails whichever way its condition points.
    EXPECT_EQ(verdict(rep, {"mae > 1e30"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"mae < -1e30"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"p99 > 1e30"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {"over(0) > 2"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(rep, {}, {"mae > 1e30"}), cmp::Verdict::Warn);

    // An empty mask (interior of a single-object image with a hole of another id everywhere): no
    // pixel, no defined metric: every condition fails.
    core::Image c = a, d = a;
    c.channels.push_back("object.id");
    d.channels.push_back("object.id");
    for (core::Image* im : {&c, &d}) {
        std::vector<float> px;
        for (size_t i = 0; i < 256; ++i) {
            px.insert(px.end(), {0.25f, 0.25f, 0.25f, float(im == &c ? 1 : 2)});
        }
        im->pixels = px;
    }
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Covered;
    cmp::Report empty = cmp::compareImages(c, d, "c", "d", o);
    EXPECT_EQ(empty.metrics.pixels, 0u);
    EXPECT_EQ(empty.pixelErrors.worstX, -1);
    EXPECT_EQ(verdict(empty, {"over(0.1) > 0.5"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(empty, {"p999 > 10"}), cmp::Verdict::Fail);
    EXPECT_EQ(verdict(empty, {"coverage_mismatch > 1000"}), cmp::Verdict::Pass);
    EXPECT_EQ(verdict(empty, {"coverage_mismatch > 255"}), cmp::Verdict::Fail);
}

TEST(CmpCondition, SortedErrorsOfALargeImageAreTheStdSortOfTheErrors) {
    // 128 x 64 pixels (the radix sort's size, over 4,096): errors in a scrambled order over many
    // binades (1e-9 .. 0.6), exact zeros and repeats among them; the sorted list must be the
    // std::sort of the errors computed the same way.
    const int w = 128, h = 64;
    auto err = [](size_t i) {
        const uint32_t k = uint32_t(i) * 2654435761u;
        return (k % 7 == 0) ? 0.0f : float(k % 1000) / 1000.0f * std::pow(10.0f, -float(k % 9)) * 0.6f;
    };
    core::Image a = image(w, h, [](size_t, int) { return 0.25f; });
    core::Image b = image(w, h, [&](size_t i, int c) { return c == 2 ? 0.25f + err(i) : 0.25f; });
    std::vector<float> expected;
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i) expected.push_back(std::abs((0.25f + err(i)) - 0.25f));
    std::sort(expected.begin(), expected.end());
    cmp::Report rep = cmp::compareImages(a, b, "a", "b", {});
    ASSERT_EQ(rep.pixelErrors.sorted.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i)
        ASSERT_EQ(std::bit_cast<uint32_t>(rep.pixelErrors.sorted[i]), std::bit_cast<uint32_t>(expected[i])) << "at " << i;
    EXPECT_GT(std::count(expected.begin(), expected.end(), 0.0f), 1000); // the zeros are there
}

TEST(CmpCondition, PercentilesOverAndLargestErrorInClosedForm) {
    // 10 x 10 pixels; pixel i errs by i / 1000 in its green channel only (largest channel error).
    core::Image a = image(10, 10, [](size_t, int) { return 0.5f; });
    core::Image b = image(10, 10, [](size_t i, int c) { return c == 1 ? 0.5f + float(i) / 1000.0f : 0.5f; });
    cmp::Report rep = cmp::compareImages(a, b, "a", "b", {});
    const cmp::PixelErrors& pe = rep.pixelErrors;
    ASSERT_EQ(pe.sorted.size(), 100u);
    // numpy.percentile: position q/100 * (n - 1) = 98.01 for p99, 98.901 for p999, between ranks.
    auto e = [&](size_t i) { return double(pe.sorted[i]); };
    EXPECT_DOUBLE_EQ(pe.percentile(99), e(98) + 0.01 * (e(99) - e(98)));
    EXPECT_NEAR(pe.percentile(99.9), e(98) + 0.901 * (e(99) - e(98)), 1e-15);
    EXPECT_NEAR(pe.percentile(99), 0.09801, 1e-6);
    EXPECT_DOUBLE_EQ(pe.percentile(100), e(99));
    EXPECT_DOUBLE_EQ(pe.percentile(0), 0.0);
    // over(T): pixels with i / 1000 > T.
    EXPECT_DOUBLE_EQ(pe.fractionOver(0.0495), 0.50);
    EXPECT_DOUBLE_EQ(pe.fractionOver(0.0), 0.99);
    EXPECT_DOUBLE_EQ(pe.fractionOver(1.0), 0.0);
    EXPECT_DOUBLE_EQ(pe.fractionOver(double(pe.sorted[10])), 0.89); // strictly above, at a stored value
    // The largest error: pixel 99 = (9, 9), its colours as stored.
    EXPECT_EQ(pe.worstX, 9);
    EXPECT_EQ(pe.worstY, 9);
    EXPECT_FLOAT_EQ(pe.worstTest[1], 0.5f + 0.099f);
    EXPECT_FLOAT_EQ(pe.worstRef[1], 0.5f);
    std::string json = cmp::toJson(rep);
    EXPECT_NE(json.find("\"largest_error\": {\n    \"x\": 9,\n    \"y\": 9"), std::string::npos) << json;
}

TEST(CmpCondition, MissingQuantityIsBadInputNamingTheComparison) {
    core::Image a = image(16, 16, [](size_t, int) { return 0.25f; });
    cmp::Report rep = cmp::compareImages(a, a, "a", "b", {});
    for (const char* e : {"specular_loss > 0.5", "hdr_flip > 0.1", "coverage_interior > 0", "diffuse_loss > 0"}) {
        try {
            cmp::judge(rep, {cmp::parseCondition(e, true, "--fail-on")}, "ref vs test");
            ADD_FAILURE() << e << " was judged without its quantity";
        } catch (const core::Error& err) {
            EXPECT_EQ(err.exitCode(), 2);
            EXPECT_NE(std::string(err.what()).find("(ref vs test)"), std::string::npos) << err.what();
        }
    }
}

TEST(CmpCondition, HdrFlipIsAutomaticAboveOneAndLdrFlipUnchanged) {
    auto ramp = [](float top) {
        return image(24, 16, [top](size_t i, int c) { return top * float(i % 24) / 23.0f * (c == 0 ? 1.0f : 0.5f); });
    };
    core::Image ldrA = ramp(1.0f), ldrB = ramp(0.9f);
    cmp::Report ldr = cmp::compareImages(ldrA, ldrB, "a", "b", {});
    EXPECT_FALSE(ldr.hdrFlip);
    // Forced on for the same pair: LDR flip is the same number either way.
    cmp::CompareOptions on;
    on.hdr = cmp::CompareOptions::Hdr::On;
    cmp::Report forced = cmp::compareImages(ldrA, ldrB, "a", "b", on);
    ASSERT_TRUE(forced.hdrFlip);
    EXPECT_EQ(*forced.metrics.flip, *ldr.metrics.flip);
    core::Image hdrA = ramp(4.0f), hdrB = ramp(3.6f);
    cmp::Report hdr = cmp::compareImages(hdrA, hdrB, "a", "b", {});
    ASSERT_TRUE(hdr.hdrFlip);
    EXPECT_GT(hdr.hdrFlip->mean, 0.0);
    EXPECT_GE(hdr.hdrFlip->range.count, 2);
    // --exposure -2 scales the 4.0 ramp to the 1.0 one: the LDR metrics equal the LDR pair's, hdr_flip
    // (of the unscaled images) is unchanged.
    cmp::CompareOptions ex;
    ex.exposure = -2;
    cmp::Report scaled = cmp::compareImages(hdrA, hdrB, "a", "b", ex);
    EXPECT_NEAR(*scaled.metrics.mae, *ldr.metrics.mae, 1e-7);
    EXPECT_NEAR(*scaled.metrics.flip, *ldr.metrics.flip, 1e-6);
    EXPECT_EQ(scaled.hdrFlip->mean, hdr.hdrFlip->mean);
    // The tone curves: 0 at 0, increasing.
    for (cmp::Tonemapper t : {cmp::Tonemapper::Aces, cmp::Tonemapper::Hable, cmp::Tonemapper::Reinhard}) {
        EXPECT_NEAR(cmp::tonemap(t, 0.0), 0.0, 1e-12) << cmp::toString(t);
        EXPECT_LT(cmp::tonemap(t, 1.0), cmp::tonemap(t, 2.0));
        EXPECT_EQ(cmp::parseTonemapper(cmp::toString(t)), t);
    }
    EXPECT_THROW(cmp::parseTonemapper("filmic"), core::Error);
}

TEST(CmpCondition, MaskImageKeepsItsNonZeroPixels) {
    // The left half differs by 0.5; a mask image keeping the right half (and a NaN pixel, which
    // counts as zero) leaves nothing to see, one keeping column 0 sees only the error.
    core::Image a = image(10, 10, [](size_t, int) { return 0.25f; });
    core::Image b = image(10, 10, [](size_t i, int) { return i % 10 < 5 ? 0.75f : 0.25f; });
    core::Image right = image(10, 10, [](size_t i, int c) { return i % 10 >= 5 && c == 2 ? 1.0f : (i == 0 ? std::nanf("") : 0.0f); });
    core::Image left = image(10, 10, [](size_t i, int) { return i % 10 == 0 ? 0.2f : 0.0f; });
    cmp::CompareOptions o;
    o.maskImage = cmp::maskFromImage(right);
    o.maskImageWidth = o.maskImageHeight = 10;
    o.maskImageName = "right.png";
    cmp::Report r = cmp::compareImages(a, b, "a", "b", o);
    EXPECT_EQ(r.metrics.pixels, 50u);
    EXPECT_EQ(*r.metrics.mae, 0.0);
    EXPECT_EQ(verdict(r, {"over(0.1) > 0"}), cmp::Verdict::Pass);
    o.maskImage = cmp::maskFromImage(left);
    cmp::Report l = cmp::compareImages(a, b, "a", "b", o);
    EXPECT_EQ(l.metrics.pixels, 10u);
    EXPECT_DOUBLE_EQ(*l.metrics.mae, 0.5);
    EXPECT_EQ(l.pixelErrors.worstX, 0);
    EXPECT_EQ(verdict(l, {"over(0.1) >= 1"}), cmp::Verdict::Fail);
    o.maskImageWidth = 5;
    o.maskImageHeight = 20;
    try {
        cmp::compareImages(a, b, "a", "b", o);
        ADD_FAILURE() << "a 5x20 mask was taken for 10x10 images";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("right.png (5x20): --mask-image must be the size"), std::string::npos) << e.what();
    }
}
