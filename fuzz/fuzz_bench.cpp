// Fuzzes the bench readers: the suite file (with the base scenes it names, expanded into jobs),
// the stored job files under jobs/ and manifest.json, given as "%%file NAME" parts of the input
// (fuzz_files.h): `%%file scenes/sphere.json`, `%%file jobs/x.json`, `%%file manifest.json`. Bad
// input must end in core::Error; anything else (a crash, a sanitizer report, another exception, a
// hang, an allocation past -malloc_limit_mb) is a bug.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "../pipeline/src/bench_store.h"
#include "core/error.h"
#include "fuzz_files.h"
#include "pipeline/bench.h"

namespace {

// Each job runs the scene loader; a suite may legally expand to many of them, which only slows
// the fuzzer. Larger products are read but not expanded (tests/bad covers the job limit).
constexpr double kMaxFuzzJobs = 64;

double jobCount(const pipeline::BenchSuite& suite) {
    double total = 0;
    for (const auto& sweep : suite.sweeps) {
        double n = 1;
        for (const auto& p : sweep.parameters) n *= double(p.values.size());
        total += n;
    }
    return total;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static fuzz::Scratch scratch;
    auto parts = fuzz::startInput(scratch, data, size);
    fuzz::writeNamedParts(scratch, parts);
    const std::filesystem::path suiteFile = scratch.dir() / "suite.json";
    scratch.write("suite.json", parts[0].data);
    auto expectOnlyCoreErrors = [](const char* what, auto&& run) {
        try {
            run();
        } catch (const core::Error&) {
            // Expected: bad input reported as a one-line error.
        } catch (const std::exception& e) {
            std::fprintf(stderr, "fuzz_bench: %s: exception other than core::Error: %s\n", what, e.what());
            std::abort();
        }
    };
    expectOnlyCoreErrors("suite", [&] {
        for (bool quick : {false, true}) {
            pipeline::BenchSuite suite = pipeline::loadBenchSuite(suiteFile, quick);
            if (jobCount(suite) > kMaxFuzzJobs) continue;
            auto jobs = pipeline::expandJobs(suite);
            SD_CHECK(double(jobs.size()) == jobCount(suite));
            for (size_t i = 0; i < jobs.size(); ++i) SD_CHECK(jobs[i].index == i);
        }
    });
    expectOnlyCoreErrors("job files", [&] {
        for (const auto& job : pipeline::store::readStoredJobs(scratch.dir())) SD_CHECK(!job.file.empty());
    });
    expectOnlyCoreErrors("manifest", [&] {
        std::string suite;
        pipeline::store::manifestJobs(scratch.dir(), &suite);
    });
    return 0;
}
