// `shadediff bench [SUITE.json|SCENE.json...] --out DIR [--quick] [--jobs N] [--shard K/N]`
// `shadediff bench merge DIR... --out DIR`
// Argument parsing only; the sweeps live in pipeline/bench.h.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/error.h"
#include "pipeline/bench.h"

namespace cli {
namespace {

struct BenchArgs {
    std::vector<std::string> files;
    std::string out;
    bool quick = false;
    int jobs = 1;
    std::string shard = "1/1";
    bool rayTwins = false;
    std::vector<std::string> mergeDirs;
    std::string mergeOut;
};

} // namespace

Command addBenchCommand(CLI::App& root) {
    auto args = std::make_shared<BenchArgs>();
    Command cmd;
    CLI::App* app = root.add_subcommand(
        "bench", "The shading-accuracy benchmark: sweeps of tessellation, shininess, light type and specular "
                 "model; results.csv, results.json and report.html in --out (docs/bench.md)");
    app->add_option("files", args->files,
                    "suite files (with \"sweeps\") or scene files (default sweep); default accuracy.json in "
                    "$SHADEDIFF_BENCH_DIR, ./bench or beside the executable (reduced by --quick)");
    app->add_option("--out", args->out, "results folder (required); jobs already stored there are not run again");
    app->add_flag("--quick", args->quick, "the reduced suite (128x96 images, each parameter's \"quick\" values)");
    app->add_option("--jobs", args->jobs, "jobs run at once on this machine (default 1)")->check(CLI::Range(1, 1024));
    app->add_option("--shard", args->shard, "K/N: run only jobs with index % N == K - 1 (job arrays; default 1/1)");
    app->add_flag("--ray-twins", args->rayTwins,
                  "use the ray caster's flat/gouraud/phong instead of OpenGL even when a context can be made");
    app->require_subcommand(0, 1);

    CLI::App* merge = app->add_subcommand("merge", "join the results folders of shards into one report");
    merge->add_option("dirs", args->mergeDirs, "results folders of `bench --shard` runs")->required();
    merge->add_option("--out", args->mergeOut, "the merged results folder")->required();

    cmd.app = app;
    cmd.run = [args, merge]() -> int {
        if (merge->parsed()) {
            std::vector<std::filesystem::path> dirs(args->mergeDirs.begin(), args->mergeDirs.end());
            size_t n = pipeline::mergeBench(dirs, args->mergeOut);
            std::printf("bench merge: %zu jobs from %zu folder%s -> %s/report.html\n", n, dirs.size(),
                        dirs.size() == 1 ? "" : "s",
                        args->mergeOut.c_str());
            return core::kExitOk;
        }
        if (args->out.empty()) core::fail("bench: --out DIR is required");
        pipeline::BenchOptions options;
        options.out = args->out;
        options.jobs = args->jobs;
        options.shard = pipeline::parseShard(args->shard);
        options.forceRayTwins = args->rayTwins;
        std::vector<std::filesystem::path> files(args->files.begin(), args->files.end());
        if (files.empty()) files.push_back(pipeline::defaultSuiteFile());
        pipeline::BenchSuite suite = pipeline::loadBenchSuites(files, args->quick);
        pipeline::BenchSummary s = pipeline::runBench(suite, options);
        std::printf("bench %s: %zu jobs in shard %s: %zu run now, %zu already stored; raster: %s\n",
                    suite.name.c_str(), s.total, args->shard.c_str(), s.ran, s.alreadyDone, s.raster.c_str());
        std::printf("bench: results in %s/results.csv, %s/results.json; report %s/report.html\n",
                    args->out.c_str(), args->out.c_str(), args->out.c_str());
        return core::kExitOk;
    };
    return cmd;
}

} // namespace cli
