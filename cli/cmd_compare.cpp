// `shadediff compare REF TEST`: metrics, masks, maps and a verdict (docs/cli.md). Parsing only; the
// work is cmp::compareFiles.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cmp/compare.h"
#include "cmp/condition.h"
#include "cmp/junit.h"
#include "core/error.h"
#include "core/image.h"
#include "core/output_file.h"

namespace cli {
namespace {

struct CompareArgs {
    std::string ref, test;
    std::string json, heatmap, signedMap, montage, junit, maskImage;
    std::string metrics;           // comma-separated; empty = all six
    std::string mask = "all";
    std::string layer;
    std::optional<double> fail, warn;
    std::vector<std::string> failOn, warnOn;
    double exposure = 0;
    std::string tonemapper = "aces";
    std::string hdr = "auto";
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
    if (!std::isfinite(a.exposure) || std::abs(a.exposure) > 64)
        core::fail("--exposure " + std::to_string(a.exposure) + ": must be a finite number of stops from -64 to 64");
    options.exposure = a.exposure;
    options.tonemapper = cmp::parseTonemapper(a.tonemapper);
    if (a.hdr == "auto") options.hdr = cmp::CompareOptions::Hdr::Auto;
    else if (a.hdr == "on") options.hdr = cmp::CompareOptions::Hdr::On;
    else if (a.hdr == "off") options.hdr = cmp::CompareOptions::Hdr::Off;
    else core::fail("--hdr '" + a.hdr + "': must be auto, on or off");
    // The conditions: --fail-on/--warn-on, and the old --fail/--warn on the chosen metric.
    std::vector<cmp::Condition> conditions;
    for (const std::string& e : a.failOn) conditions.push_back(cmp::parseCondition(e, true, "--fail-on"));
    for (const std::string& e : a.warnOn) conditions.push_back(cmp::parseCondition(e, false, "--warn-on"));
    if (a.fail) conditions.push_back(cmp::thresholdCondition(chosen, *a.fail, true));
    if (a.warn) conditions.push_back(cmp::thresholdCondition(chosen, *a.warn, false));
    for (const cmp::Condition& c : conditions)
        if (!c.scope.empty())
            core::fail(std::string(c.fail ? "--fail-on" : "--warn-on") + " '" + c.text +
                       "': compare makes one comparison, a 'NAME:' scope is for diff and --batch");
    for (const cmp::Condition& c : conditions)
        if (c.metric == "hdr_flip" && options.hdr == cmp::CompareOptions::Hdr::Off)
            core::fail(std::string(c.fail ? "--fail-on" : "--warn-on") + " '" + c.text + "': hdr_flip is off (--hdr off)");
    // Every output checked before the images are read; all written together at the end.
    const bool jsonToStdout = a.json == "-"; // the report on stdout instead of the summary
    std::vector<std::filesystem::path> outputs;
    for (const std::string* out : {&a.heatmap, &a.signedMap, &a.montage})
        if (!out->empty()) {
            core::checkImageOutputName(*out);
            outputs.emplace_back(*out);
        }
    if (!a.json.empty() && !jsonToStdout) outputs.emplace_back(a.json);
    if (!a.junit.empty()) outputs.emplace_back(a.junit);
    core::checkOutputs(outputs, {a.ref, a.test});

    if (!a.maskImage.empty()) {
        core::Image m = core::readImage(a.maskImage);
        options.maskImage = cmp::maskFromImage(m);
        options.maskImageWidth = m.width;
        options.maskImageHeight = m.height;
        options.maskImageName = a.maskImage;
    }
    cmp::Report report = cmp::compareFiles(a.ref, a.test, options);
    const cmp::Judgement judgement = cmp::judge(report, conditions);
    const cmp::Verdict verdict = judgement.verdict;

    core::OutputTransaction outputsTogether;
    if (!a.heatmap.empty()) cmp::writeHeatmap(report, a.heatmap);
    if (!a.signedMap.empty()) cmp::writeSignedMap(report, a.signedMap);
    if (!a.montage.empty()) cmp::writeMontage(report, a.montage);
    if (!a.json.empty() && !jsonToStdout) core::writeTextFile(a.json, cmp::toJson(report, &judgement));
    if (!a.junit.empty())
        core::writeTextFile(a.junit, cmp::junitXml("compare", {{a.ref + " vs " + a.test, &report, &judgement}}));
    outputsTogether.commit();
    if (jsonToStdout) { // stdout holds the JSON alone (main() checks that it was written)
        std::fputs(cmp::toJson(report, &judgement).c_str(), stdout);
        return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
    }
    if (!a.quiet) std::fputs(cmp::summary(report, &judgement).c_str(), stdout);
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
    app->add_option("--fail", args->fail, "exit 1 when the chosen metric is worse than this (for psnr, ssim: lower); the condition 'METRIC > X' (< for psnr, ssim)");
    app->add_option("--warn", args->warn, "print WARN when the chosen metric is worse than this");
    app->add_option("--fail-on", args->failOn,
                    "exit 1 when 'METRIC OP NUMBER' holds (OP > >= < <=; METRIC a report key, p99, p999 or "
                    "over(T)); repeatable; a NaN value fails")
        ->allow_extra_args(false);
    app->add_option("--warn-on", args->warnOn, "print WARN when 'METRIC OP NUMBER' holds; repeatable")
        ->allow_extra_args(false);
    app->add_option("--mask-image", args->maskImage, "compare only the pixels where this image is non-zero (within --mask)");
    app->add_option("--junit", args->junit, "write the comparison as JUnit XML (one test case with its metrics and verdict)");
    app->add_option("--exposure", args->exposure, "scale both images by 2^STOPS before the metrics (linear light)");
    app->add_option("--tonemapper", args->tonemapper, "hdr_flip's tone mapper: aces | hable | reinhard (default aces)");
    app->add_option("--hdr", args->hdr, "hdr_flip: auto (when an image holds values above 1) | on | off");
    app->add_option("--highlight-threshold", args->highlightThreshold,
                    "highlight pixels: reference specular luminance >= this fraction of its maximum (default 0.1)");
    app->add_flag("--quiet", args->quiet, "print only PASS, WARN or FAIL");
    cmd.app = app;
    cmd.run = [args]() { return runCompare(*args); };
    return cmd;
}

} // namespace cli
