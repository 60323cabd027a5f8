// cmp::splitCoverage: coverage mismatch in the silhouette band (an outline a pixel apart) against
// interior pixels (a hole: another object, or the same one farther away, where the other image
// shows no outline), and how compare reports them (summary, JSON, note).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cmp/analysis.h"
#include "cmp/compare.h"
#include "core/image.h"
#include "test_support.h"

namespace {

// A 40 x 30 image: background (id 0) with object 1, a disc of radius `radius` at depth `depth`
// (the centre at (cx, 15)); colour grey.
core::Image disc(double cx, double radius, float depth = 5.0f) {
    core::Image im;
    im.width = 40;
    im.height = 30;
    im.linear = true;
    im.channels = {"R", "G", "B", "A", "object.id", "depth.Z"};
    im.pixels.assign(size_t(40 * 30) * im.channels.size(), 0.0f);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) {
            double dx = x + 0.5 - cx, dy = y + 0.5 - 15;
            bool in = dx * dx + dy * dy <= radius * radius;
            float* p = &im.pixels[(size_t(y) * 40 + size_t(x)) * im.channels.size()];
            p[0] = p[1] = p[2] = in ? 0.5f : 0.0f;
            p[3] = in ? 1.0f : 0.0f;
            p[4] = in ? 1.0f : 0.0f;
            p[5] = in ? depth : 0.0f;
        }
    return im;
}

void setPixel(core::Image& im, int x, int y, float id, float depth) {
    float* p = &im.pixels[(size_t(y) * size_t(im.width) + size_t(x)) * im.channels.size()];
    p[4] = id;
    p[5] = depth;
}

TEST(CoverageSplit, OutlineAPixelApartIsSilhouette) {
    cmp::CoverageSplit c = cmp::splitCoverage(disc(20, 10), disc(20.6, 10));
    EXPECT_TRUE(c.fromObjectIds && c.fromDepth);
    EXPECT_GT(c.silhouette, 5u);
    EXPECT_EQ(c.interior, 0u);
}

TEST(CoverageSplit, HolesAndFartherSurfacesAreInterior) {
    core::Image ref = disc(20, 10), test = disc(20, 10);
    setPixel(ref, 20, 15, 0, 0);     // background through the middle of the disc
    setPixel(ref, 22, 12, 2, 6.0f);  // another object
    setPixel(test, 14, 19, 1, 7.0f); // the same object 40% farther: its far side
    setPixel(test, 17, 14, 1, 5.05f); // 1% farther: the same surface
    cmp::CoverageSplit c = cmp::splitCoverage(ref, test);
    EXPECT_EQ(c.interior, 3u);
    EXPECT_EQ(c.interiorDepth, 1u);
    EXPECT_EQ(c.silhouette, 0u);
    ASSERT_EQ(c.examples.size(), 3u);
    EXPECT_EQ(c.examples[0].y, 12); // row order
    EXPECT_EQ(c.examples[0].refObject, 2u);
    EXPECT_EQ(c.examples[1].x, 20);
    EXPECT_EQ(c.examples[2].testDepth, 7.0f);
}

// Object 1 fills the image as a plane seen at a grazing angle: the inverse depth falls by 0.03 a
// row (affine, as perspective makes it), so each row is 3% to 23% farther than the one above.
core::Image grazingPlane() {
    core::Image im = disc(20, 100);
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x) setPixel(im, x, y, 1, float(1.0 / (1.0 - 0.03 * y)));
    return im;
}

TEST(CoverageSplit, HoleInAGrazingPlaneIsInterior) {
    // A depth change of more than 2% per pixel along a smooth surface is no edge, so a hole in it
    // is not hidden in a "silhouette band" that covers the whole plane.
    core::Image ref = grazingPlane(), test = grazingPlane();
    setPixel(test, 20, 15, 0, 0);                           // background through a hole
    setPixel(test, 10, 20, 2, 2.0f);                        // another object
    setPixel(test, 30, 10, 1, float(1.4 / (1.0 - 0.3))); // the same object 40% farther
    cmp::CoverageSplit c = cmp::splitCoverage(ref, test);
    EXPECT_EQ(c.interior, 3u);
    EXPECT_EQ(c.interiorDepth, 1u);
    EXPECT_EQ(c.silhouette, 0u);
    // A real step in it still makes an edge: the rows below 15 40% farther in both images, with
    // the outline a row apart, is silhouette band.
    core::Image a = grazingPlane(), b = grazingPlane();
    for (int x = 0; x < 40; ++x) {
        for (int y = 15; y < 30; ++y) setPixel(a, x, y, 1, float(1.4 / (1.0 - 0.03 * y)));
        for (int y = 16; y < 30; ++y) setPixel(b, x, y, 1, float(1.4 / (1.0 - 0.03 * y)));
    }
    cmp::CoverageSplit s = cmp::splitCoverage(a, b);
    EXPECT_EQ(s.interior, 0u);
    EXPECT_EQ(s.silhouette, 0u); // same object: a depth step at an outline is no mismatch
}

TEST(CoverageSplit, WithoutDepthOnlyObjectsCount) {
    core::Image ref = disc(20, 10), test = disc(20, 10);
    setPixel(test, 18, 17, 1, 7.0f);
    test.channels.pop_back(); // drop depth.Z (the last channel of every pixel)
    std::vector<float> px;
    for (size_t i = 0; i < test.pixels.size(); ++i)
        if (i % 6 != 5) px.push_back(test.pixels[i]);
    test.pixels = px;
    cmp::CoverageSplit c = cmp::splitCoverage(ref, test);
    EXPECT_TRUE(c.fromObjectIds);
    EXPECT_FALSE(c.fromDepth);
    EXPECT_EQ(c.interior, 0u);
}

TEST(CoverageSplit, CompareReportsIt) {
    core::Image ref = disc(20, 10), test = disc(20.6, 10);
    setPixel(ref, 20, 15, 0, 0);
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior;
    cmp::Report r = cmp::compareImages(ref, test, "ref", "test", o);
    EXPECT_EQ(r.coverage.interior, 1u);
    EXPECT_EQ(r.coverageMismatch, r.coverage.silhouette + 1);
    nlohmann::json j = nlohmann::json::parse(cmp::toJson(r));
    EXPECT_EQ(j["coverage_interior"], 1);
    EXPECT_EQ(j["coverage_silhouette"], r.coverage.silhouette);
    EXPECT_EQ(j["coverage_interior_examples"][0]["x"], 20);
    std::string text = cmp::summary(r);
    EXPECT_NE(text.find("interior mismatch 1 ("), std::string::npos) << text;
    EXPECT_NE(text.find("note       1 interior coverage pixels"), std::string::npos) << text;
}

// From files (compare's path, which reads only the channels it uses): the same split as in memory,
// the depth layer included (the command line once left depth.Z unread and counted no farther surface).
TEST(CoverageSplit, FromFilesIsTheSplitOfTheImages) {
    core::Image ref = disc(20, 10), test = disc(20, 10);
    setPixel(ref, 20, 15, 0, 0);
    setPixel(test, 14, 19, 1, 7.0f); // the same object 40% farther
    testutil::TempDir dir("coverage_files");
    core::writeImage(ref, dir / "ref.exr");
    core::writeImage(test, dir / "test.exr");
    cmp::Report r = cmp::compareFiles(dir / "ref.exr", dir / "test.exr", cmp::CompareOptions{});
    const cmp::CoverageSplit c = cmp::splitCoverage(ref, test);
    EXPECT_TRUE(r.coverage.fromDepth);
    EXPECT_EQ(r.coverage.interior, c.interior);
    EXPECT_EQ(r.coverage.interiorDepth, 1u);
    EXPECT_EQ(c.interiorDepth, 1u);
}

// A test that misses the whole object equals the reference over the interior mask (which leaves the
// object's pixels out) but is never called identical.
TEST(CoverageSplit, AMissingObjectIsNeverIdentical) {
    core::Image ref = disc(20, 10), test = disc(20, 0); // the test sees background only
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior;
    cmp::Report r = cmp::compareImages(ref, test, "ref", "test", o);
    ASSERT_TRUE(r.metrics.mae.has_value());
    EXPECT_EQ(*r.metrics.mae, 0.0); // equal where both see the background
    EXPECT_GT(r.coverageMismatch, 300u);
    EXPECT_FALSE(r.metrics.identical);
    EXPECT_EQ(nlohmann::json::parse(cmp::toJson(r))["identical"], false);
    EXPECT_NE(cmp::summary(r).find("inf dB (equal over the mask, coverage differs)"), std::string::npos)
        << cmp::summary(r);
    // The same images with nothing missing are identical.
    EXPECT_TRUE(cmp::compareImages(ref, ref, "ref", "ref", o).metrics.identical);
}

} // namespace
