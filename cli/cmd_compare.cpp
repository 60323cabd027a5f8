// `shadediff compare REF TEST`: metrics, masks, maps and a verdict (docs/cli.md). Parsing only; the
// work is cmp::compareFiles.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cmp/compare.h"
#include "core/error.h"
#include "core/image.h"
#include "core/output_file.h"

namespace cli {
namespace {

struct CompareArgs {
    std::string ref, test;
    std::string json, heatmap, signedMap, montage;
    std::string metrics;           // comma-separated; empty = all six
    std::string mask = "all";
    std::string layer;
    std::optional<double> fail, warn;
    double highlightThreshold = 0.1;
    bool quiet = false;
};

int runCompare(const CompareArgs& a) {
    cmp::CompareOptions options;
    if (!a.metrics.empty()) options.metrics = cmp::parseMetricList(a.metrics);
    options.mask = cmp::parseMaskMode(a.mask);
    options.layer = a.layer == "color" || a.layer == "total" ? "" : a.layer;
    if (!(a.highlightThreshold > 0 && a.highlightThreshold <= 1))
        core::fail("--highlight-threshold " + std::to_string(a.highlightThreshold) + ": must be in (0, 1]");
    options.analysis.threshold = a.highlightThreshold;
    // The judged metric and the heat map's: the first of --metric, flip when all six are computed.
    cmp::Metric chosen = a.metrics.empty() ? cmp::Metric::Flip : options.metrics.front();
    options.heatmapMetric = chosen;
    options.keepMaps = !a.heatmap.empty() || !a.signedMap.empty() || !a.montage.empty();
    // A NaN threshold would make every comparison pass (NaN compares false); inf is no threshold.
    if (a.fail && !std::isfinite(*a.fail))
        core::fail("--fail " + std::to_string(*a.fail) + ": the threshold must be a finite number");
    if (a.warn && !std::isfinite(*a.warn))
        core::fail("--warn " + std::to_string(*a.warn) + ": the threshold must be a finite number");
    if (a.fail && a.warn) {
        bool higher = cmp::higherIsBetter(chosen);
        if (higher ? *a.warn < *a.fail : *a.warn > *a.fail)
            core::fail("--warn " + std::to_string(*a.warn) + " is beyond --fail " + std::to_string(*a.fail) + " for " +
                       cmp::toString(chosen) + (higher ? " (higher is better: warn must be >= fail)" : " (warn must be <= fail)"));
    }
    // Every output checked before the images are read; all written together at the end.
    const bool jsonToStdout = a.json == "-"; // the report on stdout instead of the summary
    std::vector<std::filesystem::path> outputs;
    for (const std::string* out : {&a.heatmap, &a.signedMap, &a.montage})
        if (!out->empty()) {
            core::checkImageOutputName(*out);
            outputs.emplace_back(*out);
        }
    if (!a.json.empty() && !jsonToStdout) outputs.emplace_back(a.json);
    core::checkOutputs(outputs, {a.ref, a.test});

    cmp::Report report = cmp::compareFiles(a.ref, a.test, options);
    cmp::Verdict verdict = cmp::judge(report, chosen, a.fail, a.warn);
    std::optional<cmp::Metric> judged;
    if (a.fail || a.warn) judged = chosen;

    core::OutputTransaction outputsTogether;
    if (!a.heatmap.empty()) cmp::writeHeatmap(report, a.heatmap);
    if (!a.signedMap.empty()) cmp::writeSignedMap(report, a.signedMap);
    if (!a.montage.empty()) cmp::writeMontage(report, a.montage);
    if (!a.json.empty() && !jsonToStdout) core::writeTextFile(a.json, cmp::toJson(report, verdict, judged));
    outputsTogether.commit();
    if (jsonToStdout) { // stdout holds the JSON alone (main() checks that it was written)
        std::fputs(cmp::toJson(report, verdict, judged).c_str(), stdout);
        return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
    }
    if (!a.quiet) std::fputs(cmp::summary(report, verdict, judged).c_str(), stdout);
    else std::printf("%s\n", cmp::toString(verdict));
    return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
}

} // namespace

Command addCompareCommand(CLI::App& root) {
    auto args = std::make_shared<CompareArgs>();
    Command cmd;
    CLI::App* app = root.add_subcommand("compare", "Compare a test image against a reference: metrics, masks, maps");
    app->add_option("REF", args->ref, "reference image (any format OpenImageIO reads)")->required();
    app->add_option("TEST", args->test, "test image, same size")->required();
    app->add_option("--json", args->json, "write the report as JSON (- for stdout, instead of the summary)");
    app->add_option("--heatmap", args->heatmap, "write the per-pixel error of the chosen metric (magma, with a colour bar)");
    app->add_option("--signed", args->signedMap, "write a signed map: blue where the test is darker, orange where brighter");
    app->add_option("--montage", args->montage, "write reference | test | error side by side");
    app->add_option("--metric", args->metrics,
                    "metrics to compute, comma-separated: mae, rmse, psnr, max_abs, ssim, flip (default all; the "
                    "first is judged and mapped, flip when absent)");
    app->add_option("--mask", args->mask, "all | covered | interior (needs object.id in both files)");
    app->add_option("--layer", args->layer, "compare an EXR AOV layer (specular, diffuse, ...) instead of the total");
    app->add_option("--fail", args->fail, "exit 1 when the chosen metric is worse than this (for psnr, ssim: lower)");
    app->add_option("--warn", args->warn, "print WARN when the chosen metric is worse than this");
    app->add_option("--highlight-threshold", args->highlightThreshold,
                    "highlight pixels: reference specular luminance >= this fraction of its maximum (default 0.1)");
    app->add_flag("--quiet", args->quiet, "print only PASS, WARN or FAIL");
    cmd.app = app;
    cmd.run = [args]() { return runCompare(*args); };
    return cmd;
}

} // namespace cli
