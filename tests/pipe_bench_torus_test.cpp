// `bench` on a torus: the reference of every job is the analytic torus (not the mesh, which ray
// `phong` draws), so Phong's error against it is the tessellation's and falls as the mesh is
// refined, while Phong against ray phong on the same mesh is 0 (the ray twins).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/scene.h"
#include "pipeline/bench.h"

namespace {

namespace fs = std::filesystem;

TEST(BenchTorus, GouraudAndPhongAreMeasuredAgainstTheAnalyticTorus) {
    fs::path dir = fs::temp_directory_path() / ("shadediff-bench-torus-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    fs::path suite = dir / "torus-suite.json";
    std::ofstream(suite) << R"({ "name": "torus", "image": { "width": 96, "height": 72 },
      "sweeps": [ { "name": "torus", "scene": ")" << SHADEDIFF_SOURCE_DIR << R"(/bench/scenes/torus.json",
        "parameters": [ { "name": "segments", "role": "tessellation",
          "paths": ["/objects/0/segments", "/objects/0/rings"],
          "values": [[16, 8], [64, 32]], "labels": ["16", "64"] } ] } ] })";
    std::vector<pipeline::BenchJob> jobs = pipeline::expandJobs(pipeline::loadBenchSuite(suite, false));
    ASSERT_EQ(jobs.size(), 2u);
    double phongRmse[2] = {0, 0}, gouraudRmse[2] = {0, 0};
    for (size_t j = 0; j < jobs.size(); ++j) {
        for (const pipeline::BenchRow& row : pipeline::runBenchJob(jobs[j], false, 0)) {
            EXPECT_EQ(row.text("reference"), "analytic torus");
            std::string mode = row.text("mode");
            if (mode == "phong") {
                phongRmse[j] = *row.number("rmse");
                EXPECT_EQ(*row.number("mesh_rmse"), 0.0) << "the ray twin of phong is ray phong";
            }
            if (mode == "gouraud") gouraudRmse[j] = *row.number("rmse");
        }
        EXPECT_GT(phongRmse[j], 0.0) << "phong on a mesh cannot equal the analytic torus";
        EXPECT_GT(gouraudRmse[j], phongRmse[j]);
    }
    // 4x the segments and rings: about 16x less error in Phong (second order), at least 8x here.
    EXPECT_GT(phongRmse[0] / phongRmse[1], 8.0);
    fs::remove_all(dir);
}

// expandJobs checks every job's scene with the loader and keeps the files they read for the runs:
// the default suite's four photo jobs read gravel.png once (the checker texture is generated).
TEST(BenchFiles, ExpandingTheSuiteReadsEachFileOnceForEveryJob) {
    std::vector<pipeline::BenchJob> jobs =
        pipeline::expandJobs(pipeline::loadBenchSuite(fs::path(SHADEDIFF_SOURCE_DIR) / "bench/accuracy.json", true));
    ASSERT_GT(jobs.size(), 4u);
    ASSERT_TRUE(jobs.front().files);
    for (const pipeline::BenchJob& j : jobs) EXPECT_EQ(j.files, jobs.front().files) << j.id;
    EXPECT_EQ(jobs.front().files->reads(), 1u);
    for (const pipeline::BenchJob& j : jobs) // what runBenchJob loads
        if (j.sweep == "texture-photo")
            core::loadSceneFromText(j.sceneText, "job", j.sceneFile.parent_path(), j.files.get());
    EXPECT_EQ(jobs.front().files->reads(), 1u);
}

} // namespace
