// `diff --test NAME=FILE`: an image made elsewhere enters the comparisons as our renders do. An
// EXR written from our own frame must give exactly the metrics the frame gave in memory.
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "pipeline/diff.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

constexpr int kW = 64, kH = 48;

const pipeline::DiffEntry* find(const pipeline::DiffResult& r, const std::string& test, const std::string& against) {
    for (const auto& e : r.entries)
        if (e.test == test && e.against == against) return &e;
    return nullptr;
}

pipeline::DiffOptions options() {
    pipeline::DiffOptions o;
    o.progress = false;
    return o;
}

// This test process's folder, removed when the process exits.
fs::path work() {
    static const testutil::TempDir dir("diff-external");
    return dir.path;
}

} // namespace

TEST(DiffExternal, AnExrOfOurOwnFrameGivesTheSameMetricsAsTheFrame) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "spot-on-plane.json");
    core::setImageSize(scene, kW, kH);
    const fs::path dir = work();
    const pipeline::DiffResult own = pipeline::computeDiff(scene, "spot-on-plane.json", options());
    ASSERT_TRUE(own.rasterAvailable) << own.fallbackReason;
    for (const auto& r : own.renders)
        if (r.name == "raster-gouraud") core::writeFrame(r.frame, dir / "gouraud.exr");

    pipeline::DiffOptions o = options();
    o.tests = {{"mine", dir / "gouraud.exr"}};
    o.ownTests = false;
    const pipeline::DiffResult r = pipeline::computeDiff(scene, "spot-on-plane.json", o);
    ASSERT_EQ(r.renders.size(), 3u); // reference, ray-phong, mine: no raster images of ours
    EXPECT_EQ(r.renders.back().renderer, "external");
    for (const char* against : {"reference", "ray-phong"}) {
        SCOPED_TRACE(against);
        const auto* mine = find(r, "mine", against);
        const auto* ours = find(own, "raster-gouraud", against);
        ASSERT_TRUE(mine && ours);
        EXPECT_EQ(*mine->report.metrics.rmse, *ours->report.metrics.rmse);
        EXPECT_EQ(*mine->report.metrics.flip, *ours->report.metrics.flip);
        ASSERT_TRUE(mine->report.specular && ours->report.specular); // the EXR carries our layers
        EXPECT_EQ(mine->report.specular->loss, ours->report.specular->loss);
        EXPECT_GT(mine->report.specular->loss, 0.9); // Gouraud misses the spot, whoever renders it
    }
}

TEST(DiffExternal, BadTestsAreRefusedBeforeRendering) {
    core::Scene scene = core::loadScene(fs::path(SHADEDIFF_SCENES) / "default.json");
    core::setImageSize(scene, kW, kH);
    const fs::path dir = work();
    core::Scene small = scene;
    core::setImageSize(small, 8, 6);
    core::Frame f;
    f.resize(8, 6, glm::vec3(0));
    core::writeFrame(f, dir / "small.exr");
    auto run = [&](std::vector<pipeline::ExternalTest> tests) {
        pipeline::DiffOptions o = options();
        o.tests = std::move(tests);
        pipeline::computeDiff(scene, "default.json", o);
    };
    EXPECT_THROW(run({{"reference", dir / "small.exr"}}), core::Error); // one of our names
    EXPECT_THROW(run({{"a b", dir / "small.exr"}}), core::Error);       // not a file-name word
    EXPECT_THROW(run({{"x", dir / "small.exr"}, {"x", dir / "small.exr"}}), core::Error);
    EXPECT_THROW(run({{"x", dir / "small.exr"}}), core::Error);         // 8 x 6, the diff is 64 x 48
    EXPECT_THROW(run({{"x", dir / "missing.exr"}}), core::Error);
}
