// Where `shadediff compare REF TEST` spends its time once main() runs, phase by phase, on two
// files: the decode of the pair (both at once, as compare reads them) and of one file alone, the
// four pointwise metrics (one pass), SSIM, FLIP, HDR-FLIP, the highlight analyses, the rest of the
// report (masks, coverage, the sorted per-pixel errors behind p99 / p999), the three maps written
// as PNG, and the JSON and summary text. The start-up before main() is the script's to measure
// (bench/cmp_phases.sh times `shadediff --version`).
//   build/bench/cmp_phases REF TEST [REPEATS]      (docs/performance.md, "Comparator")
// Each phase runs REPEATS times (default 5) in this process; printed: the median wall time in ms
// and the CPU time (every thread) of the median run, one line "phase wall_ms cpu_ms" each.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "cmp/compare.h"
#include "core/error.h"
#include "core/image.h"

namespace {

double cpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Runs `f` `repeats` times; prints the median wall time and that run's CPU time.
void phase(const char* name, int repeats, const std::function<void()>& f) {
    std::vector<std::pair<double, double>> runs;
    for (int i = 0; i < repeats; ++i) {
        const double c0 = cpuSeconds();
        const auto t0 = std::chrono::steady_clock::now();
        f();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        runs.emplace_back(wall, cpuSeconds() - c0);
    }
    std::sort(runs.begin(), runs.end());
    const auto& m = runs[runs.size() / 2];
    std::printf("%-22s %9.1f %9.1f\n", name, 1e3 * m.first, 1e3 * m.second);
    std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: cmp_phases REF TEST [REPEATS]\n");
        return 2;
    }
    const std::filesystem::path refFile = argv[1], testFile = argv[2];
    const int repeats = argc > 3 ? std::max(1, std::atoi(argv[3])) : 5;
    try {
        cmp::CompareOptions all; // the defaults of `compare REF TEST`
        std::printf("%-22s %9s %9s\n", "phase", "wall_ms", "cpu_ms");
        cmp::ImagePair pair;
        phase("decode_pair", repeats, [&] { pair = cmp::readPair(refFile, testFile, all); });
        phase("decode_one", repeats, [&] {
            core::Image one = core::readImage(refFile, [](const std::vector<std::string>& names) {
                return cmp::channelsUsed(names, "");
            });
        });
        cmp::RgbImage a = cmp::extractRgb(pair.ref, "", "ref"), b = cmp::extractRgb(pair.test, "", "test");
        const cmp::Mask everything{a.width, a.height, {}, 0, false};
        cmp::MetricOptions mo;
        mo.refIsSrgb = !pair.ref.linear;
        mo.testIsSrgb = !pair.test.linear;
        auto metrics = [&](std::vector<cmp::Metric> ms) {
            cmp::MetricOptions o = mo;
            o.metrics = std::move(ms);
            return [&a, &b, &everything, o] { cmp::computeMetrics(a, b, everything, o); };
        };
        using cmp::Metric;
        phase("pointwise_4", repeats, metrics({Metric::Mae, Metric::Rmse, Metric::Psnr, Metric::MaxAbs}));
        phase("ssim", repeats, metrics({Metric::Ssim}));
        phase("flip", repeats, metrics({Metric::Flip}));
        if (pair.ref.linear && pair.test.linear)
            phase("hdr_flip", repeats, [&] { cmp::hdrFlip(a, b, cmp::Tonemapper::Aces); });
        // The report without the metrics' own cost: masks, coverage, p99 / p999, notes (max_abs
        // alone is one cheap pass), then the same with the specular and diffuse analyses.
        cmp::CompareOptions base = all;
        base.metrics = {Metric::MaxAbs};
        base.hdr = cmp::CompareOptions::Hdr::Off;
        base.analyzeLayers = false;
        phase("report_rest", repeats, [&] { cmp::compareImages(pair.ref, pair.test, "ref", "test", base); });
        cmp::CompareOptions withLayers = base;
        withLayers.analyzeLayers = true;
        phase("report_rest+analyses", repeats, [&] { cmp::compareImages(pair.ref, pair.test, "ref", "test", withLayers); });
        phase("compare_all", repeats, [&] { cmp::compareImages(pair.ref, pair.test, "ref", "test", all); });
        cmp::CompareOptions maps = all;
        maps.keepMaps = true;
        cmp::Report report = cmp::compareImages(pair.ref, pair.test, "ref", "test", maps);
        const std::filesystem::path dir = std::filesystem::temp_directory_path();
        phase("maps_3_png", repeats, [&] {
            cmp::writeHeatmap(report, dir / "cmp_phases_heat.png");
            cmp::writeSignedMap(report, dir / "cmp_phases_signed.png");
            cmp::writeMontage(report, dir / "cmp_phases_montage.png");
        });
        phase("json+summary", repeats, [&] {
            std::string text = cmp::toJson(report, nullptr) + cmp::summary(report, nullptr);
            if (text.empty()) std::abort();
        });
        for (const char* f : {"cmp_phases_heat.png", "cmp_phases_signed.png", "cmp_phases_montage.png"})
            std::filesystem::remove(dir / f);
    } catch (const core::Error& e) {
        std::fprintf(stderr, "cmp_phases: %s\n", e.what());
        return e.exitCode();
    }
    return 0;
}
