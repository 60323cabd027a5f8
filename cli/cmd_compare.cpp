// `shadediff compare REF TEST`: metrics, masks, maps and a verdict (docs/cli.md). Parsing only; the
// work is cmp::compareFiles.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "cli/commands.h"
#include "cmp/batch.h"
#include "cmp/compare.h"
#include "cmp/condition.h"
#include "cmp/junit.h"
#include "core/error.h"
#include "core/image.h"
#include "core/image_metadata.h"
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
    std::optional<std::string> objects; // --object ID,... (ids or names)
    bool perObject = false;
    std::string batch;             // --batch FILE.json
    bool quiet = false;
};

// The object ids the reference's object.id shows (none without the layer), ascending.
std::vector<uint32_t> shownIds(const core::Image& ref) {
    std::vector<uint32_t> ids;
    if (auto all = cmp::objectIds(ref)) {
        std::vector<uint8_t> seen;
        for (uint32_t id : *all) {
            if (id >= seen.size()) seen.resize(size_t(id) + 1, 0);
            seen[id] = 1;
        }
        for (size_t id = 1; id < seen.size(); ++id)
            if (seen[id]) ids.push_back(uint32_t(id));
    }
    return ids;
}

// --batch: every entry compared with the command line's options as defaults and judged on its own
// conditions plus the command line's; one table row / JSON entry / JUnit case each.
int runBatch(const CompareArgs& a, const cmp::CompareOptions& defaults, const std::vector<cmp::Condition>& common) {
    const std::vector<cmp::BatchEntry> entries = cmp::readBatch(a.batch);
    const bool jsonToStdout = a.json == "-";
    std::vector<std::filesystem::path> outputs, inputs = {a.batch};
    if (!a.json.empty() && !jsonToStdout) outputs.emplace_back(a.json);
    if (!a.junit.empty()) outputs.emplace_back(a.junit);
    for (const cmp::BatchEntry& e : entries) {
        inputs.push_back(e.reference);
        inputs.push_back(e.test);
        if (e.maskImage) inputs.push_back(*e.maskImage);
    }
    core::checkOutputs(outputs, inputs);
    std::vector<cmp::Report> reports;
    std::vector<cmp::Judgement> judgements;
    for (const cmp::BatchEntry& e : entries) {
        // Any error of an entry (a missing file, an unknown object, a layer it lacks) names the batch
        // file and the entry.
        try {
            cmp::CompareOptions o = defaults;
            if (e.mask) o.mask = cmp::parseMaskMode(*e.mask);
            if (e.layer) o.layer = *e.layer == "color" || *e.layer == "total" ? "" : *e.layer;
            if (e.maskImage) {
                core::Image m = core::readImage(*e.maskImage);
                o.maskImage = cmp::maskFromImage(m);
                o.maskImageWidth = m.width;
                o.maskImageHeight = m.height;
                o.maskImageName = e.maskImage->string();
            }
            cmp::ImagePair pair = cmp::readPair(e.reference, e.test, o);
            o.objectNames = pair.refObjectNames;
            if (e.object)
                o.objects = cmp::parseObjectItems(*e.object, o.objectNames, e.reference.string(), shownIds(pair.ref),
                                                  pair.refNamesProblem);
            reports.push_back(cmp::compareImages(pair.ref, pair.test, e.reference.string(), e.test.string(), o));
            std::vector<cmp::Condition> conditions = e.conditions;
            conditions.insert(conditions.end(), common.begin(), common.end());
            judgements.push_back(cmp::judge(reports.back(), conditions, e.name));
        } catch (const core::Error& err) {
            throw core::Error(a.batch + ": entry '" + core::printableName(e.name) + "': " + err.what(), err.exitCode());
        }
    }
    const cmp::Verdict verdict = cmp::worstVerdict(judgements);
    std::vector<std::string> names;
    for (const cmp::BatchEntry& e : entries) names.push_back(e.name);
    std::vector<cmp::JunitCase> cases;
    for (size_t i = 0; i < entries.size(); ++i) cases.push_back({entries[i].name, &reports[i], &judgements[i]});
    const std::string json = cmp::batchJson(a.batch, names, reports, judgements);
    core::OutputTransaction outputsTogether;
    if (!a.json.empty() && !jsonToStdout) core::writeTextFile(a.json, json);
    if (!a.junit.empty()) core::writeTextFile(a.junit, cmp::junitXml("compare", cases));
    outputsTogether.commit();
    if (jsonToStdout) std::fputs(json.c_str(), stdout);
    else if (!a.quiet) std::fputs(cmp::batchSummary(names, reports, judgements).c_str(), stdout);
    else std::printf("%s\n", cmp::toString(verdict));
    return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
}

int runCompare(const CompareArgs& a) {
    if (a.batch.empty() == (a.ref.empty() || a.test.empty()))
        core::fail(a.batch.empty() ? "compare: give REF and TEST, or --batch FILE.json"
                                   : "compare --batch " + a.batch + ": REF and TEST come from the batch file, not the command line");
    if (!a.batch.empty())
        for (auto [given, option] : {std::pair{!a.heatmap.empty(), "--heatmap"}, std::pair{!a.signedMap.empty(), "--signed"},
                                     std::pair{!a.montage.empty(), "--montage"}, std::pair{!a.maskImage.empty(), "--mask-image"},
                                     std::pair{a.objects.has_value(), "--object"}, std::pair{a.perObject, "--per-object"}})
            if (given)
                core::fail(std::string(option) + " is not for --batch " + a.batch +
                           " (maps are per comparison; mask_image and object are keys of an entry)");
    cmp::CompareOptions options;
    if (!a.metrics.empty()) options.metrics = cmp::parseMetricList(a.metrics);
    options.mask = cmp::parseMaskMode(a.mask);
    options.layer = a.layer == "color" || a.layer == "total" ? "" : a.layer;
    cmp::checkHighlightThreshold(a.highlightThreshold, "--highlight-threshold");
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
    cmp::checkExposure(a.exposure, "--exposure");
    options.exposure = a.exposure;
    options.tonemapper = cmp::parseTonemapper(a.tonemapper);
    options.hdr = cmp::parseHdr(a.hdr, "--hdr");
    // The conditions: --fail-on/--warn-on, and the old --fail/--warn on the chosen metric.
    std::vector<cmp::Condition> conditions;
    for (const std::string& e : a.failOn) conditions.push_back(cmp::parseCondition(e, true, "--fail-on"));
    for (const std::string& e : a.warnOn) conditions.push_back(cmp::parseCondition(e, false, "--warn-on"));
    if (a.fail) conditions.push_back(cmp::thresholdCondition(chosen, *a.fail, true));
    if (a.warn) conditions.push_back(cmp::thresholdCondition(chosen, *a.warn, false));
    // Also with --batch: the command line's conditions apply to every entry alike.
    cmp::checkSingleComparisonConditions(conditions, options.hdr, "--fail-on", "--warn-on", "--hdr off");
    if (!a.batch.empty()) return runBatch(a, options, conditions);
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
    cmp::ImagePair pair = cmp::readPair(a.ref, a.test, options);
    options.objectNames = pair.refObjectNames;
    if (a.objects) options.objects = cmp::parseObjectList(*a.objects, options.objectNames, a.ref, shownIds(pair.ref),
                                                          pair.refNamesProblem);
    cmp::Report report = cmp::compareImages(pair.ref, pair.test, a.ref, a.test, options);
    // --per-object: every condition judged on each object (cmp::compareEachObject), the whole image
    // reported but not judged; the verdict is the worst object's.
    std::vector<cmp::Report> perObject;
    std::vector<cmp::Judgement> judgements;
    if (a.perObject) {
        if (!pair.refNamesProblem.empty())
            core::fail(a.ref + ": " + pair.refNamesProblem + " (--per-object labels each object by its name)");
        cmp::CompareOptions each = options;
        each.keepMaps = false;
        perObject = cmp::compareEachObject(pair.ref, pair.test, a.ref, a.test, each);
        for (size_t id = 1; id <= options.objectNames.size(); ++id) {
            bool listed = options.objects.empty() ||
                          std::find(options.objects.begin(), options.objects.end(), uint32_t(id)) != options.objects.end();
            bool seen = std::any_of(perObject.begin(), perObject.end(), [&](const cmp::Report& r) { return r.objects[0] == id; });
            if (listed && !seen)
                report.notes.push_back("object " + std::to_string(id) + " " + core::printableName(options.objectNames[id - 1]) +
                                       " covers no pixel of the reference: it is not compared");
        }
        for (const cmp::Report& r : perObject)
            judgements.push_back(cmp::judge(r, conditions, "object " + std::to_string(r.objects[0])));
    } else {
        judgements.push_back(cmp::judge(report, conditions));
    }
    const cmp::Verdict verdict = cmp::worstVerdict(judgements);
    if (a.perObject && perObject.empty() && !conditions.empty())
        core::fail(a.ref + ": --per-object: the reference shows no object, nothing to judge");
    auto jsonText = [&] {
        return a.perObject ? cmp::perObjectJson(report, perObject, judgements) : cmp::toJson(report, &judgements[0]);
    };
    std::vector<cmp::JunitCase> cases;
    if (a.perObject)
        for (size_t i = 0; i < perObject.size(); ++i) {
            const cmp::Report& r = perObject[i];
            cases.push_back({a.ref + " vs " + a.test + " object " + std::to_string(r.objects[0]) +
                                 (r.objectNames[0].empty() ? "" : " " + r.objectNames[0]),
                             &r, &judgements[i]});
        }
    else
        cases.push_back({a.ref + " vs " + a.test, &report, &judgements[0]});

    core::OutputTransaction outputsTogether;
    if (!a.heatmap.empty()) cmp::writeHeatmap(report, a.heatmap);
    if (!a.signedMap.empty()) cmp::writeSignedMap(report, a.signedMap);
    if (!a.montage.empty()) cmp::writeMontage(report, a.montage);
    if (!a.json.empty() && !jsonToStdout) core::writeTextFile(a.json, jsonText());
    if (!a.junit.empty()) core::writeTextFile(a.junit, cmp::junitXml("compare", cases));
    outputsTogether.commit();
    if (jsonToStdout) { // stdout holds the JSON alone (main() checks that it was written)
        std::fputs(jsonText().c_str(), stdout);
        return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
    }
    if (!a.quiet)
        std::fputs((a.perObject ? cmp::perObjectSummary(report, perObject, judgements)
                                : cmp::summary(report, &judgements[0])).c_str(), stdout);
    else std::printf("%s\n", cmp::toString(verdict));
    return verdict == cmp::Verdict::Fail ? core::kExitFail : core::kExitOk;
}

} // namespace

Command addCompareCommand(CLI::App& root) {
    auto args = std::make_shared<CompareArgs>();
    Command cmd;
    CLI::App* app = root.add_subcommand("compare", "Compare a test image against a reference: metrics, masks, maps");
    app->add_option("REF", args->ref, "reference image (any format OpenImageIO reads)");
    app->add_option("TEST", args->test, "test image, same size");
    app->add_option("--batch", args->batch,
                    "many comparisons from a JSON file: [{name, reference, test, fail_on, warn_on, mask, layer, object, "
                    "mask_image}], paths relative to it; one row, JSON entry and JUnit case each");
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
    app->add_option("--object", args->objects,
                    "compare only these objects of the reference's object.id: ids or names (as ray/raster store "
                    "them), comma-separated");
    app->add_flag("--per-object", args->perObject,
                  "every metric per object of the reference (table, JSON per_object, a JUnit case each); the "
                  "conditions are judged on each object");
    app->add_flag("--quiet", args->quiet, "print only PASS, WARN or FAIL");
    cmd.app = app;
    cmd.run = [args]() { return runCompare(*args); };
    return cmd;
}

} // namespace cli
