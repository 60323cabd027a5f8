// The compare job: prepares two images (layer, colour encoding, mask), computes the metrics and the
// highlight analyses, and formats the JSON report and the one-screen summary.
#include "cmp/compare.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <sstream>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_reduce.h>

#include "cmp/condition.h"
#include "core/error.h"
#include "core/format.h"
#include "core/image_metadata.h"

namespace cmp {

const char* toString(Verdict verdict) {
    switch (verdict) {
    case Verdict::None: return "NOT JUDGED";
    case Verdict::Pass: return "PASS";
    case Verdict::Warn: return "WARN";
    case Verdict::Fail: return "FAIL";
    }
    return "?";
}

namespace {

bool contains(const std::vector<Metric>& ms, Metric m) {
    return std::find(ms.begin(), ms.end(), m) != ms.end();
}

std::string sizeText(const core::Image& im) {
    return std::to_string(im.width) + "x" + std::to_string(im.height);
}

double maskedMean(const std::vector<float>& map, const Mask& mask) {
    struct Acc {
        double sum = 0;
        size_t n = 0;
    };
    Acc a = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<size_t>(0, map.size(), 1 << 15), Acc{},
        [&](const tbb::blocked_range<size_t>& r, Acc acc) {
            for (size_t i = r.begin(); i < r.end(); ++i)
                if (mask.kept(i)) {
                    acc.sum += map[i];
                    ++acc.n;
                }
            return acc;
        },
        [](Acc x, const Acc& y) {
            x.sum += y.sum;
            x.n += y.n;
            return x;
        });
    return a.n ? a.sum / double(a.n) : std::nan("");
}

// Sorts values that are all >= +0 and finite (no -0, no NaN): their bit patterns, read as unsigned
// integers, order as the values do, so a radix sort on 11-bit digits (three passes) sorts them, in
// linear time (std::sort took ~0.1 s of compare's CPU on a 1920x1080 pair). The same order as
// std::sort: equal values have equal bits.
void sortNonNegative(std::vector<float>& values) {
    const size_t n = values.size();
    if (n < (size_t(1) << 12)) {
        std::sort(values.begin(), values.end());
        return;
    }
    std::vector<uint32_t> keys(n), other(n);
    for (size_t i = 0; i < n; ++i) keys[i] = std::bit_cast<uint32_t>(values[i]);
    for (int shift = 0; shift < 32; shift += 11) {
        std::array<size_t, 2048> start{};
        for (uint32_t k : keys) ++start[(k >> shift) & 2047];
        size_t at = 0;
        for (size_t& s : start) at += std::exchange(s, at);
        for (uint32_t k : keys) other[start[(k >> shift) & 2047]++] = k;
        keys.swap(other);
    }
    for (size_t i = 0; i < n; ++i) values[i] = std::bit_cast<float>(keys[i]);
}

// The largest channel error at each mask pixel, sorted, and where the largest lies.
PixelErrors pixelErrors(const RgbImage& a, const RgbImage& b, const Mask& mask) {
    PixelErrors pe;
    pe.sorted.reserve(mask.count());
    for (size_t i = 0; i < a.pixelCount(); ++i) {
        if (!mask.kept(i)) continue;
        float e = 0;
        bool nan = false;
        for (int c = 0; c < 3; ++c) {
            float d = std::abs(b.plane(c)[i] - a.plane(c)[i]);
            if (!std::isfinite(d)) nan = true;
            else e = std::max(e, d);
        }
        if (nan) {
            ++pe.nanPixels;
            continue;
        }
        pe.sorted.push_back(e);
        if (pe.worstX < 0 || e > pe.worst) {
            pe.worst = e;
            pe.worstX = int(i % size_t(a.width));
            pe.worstY = int(i / size_t(a.width));
            for (int c = 0; c < 3; ++c) {
                pe.worstRef[c] = a.plane(c)[i];
                pe.worstTest[c] = b.plane(c)[i];
            }
        }
    }
    sortNonNegative(pe.sorted); // each e is max(+0, |d|): >= +0, finite
    return pe;
}

bool aboveOne(const RgbImage& im) {
    for (int c = 0; c < 3; ++c)
        for (float v : im.plane(c))
            if (v > 1.0f && std::isfinite(v)) return true;
    return false;
}

} // namespace

std::vector<uint8_t> maskFromImage(const core::Image& image) {
    const size_t n = size_t(image.width) * size_t(image.height), nc = image.channels.size();
    std::vector<uint8_t> keep(n, 0);
    for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < nc; ++c) {
            float v = image.pixels[i * nc + c];
            if (v != 0.0f && !std::isnan(v)) keep[i] = 1;
        }
    return keep;
}

double PixelErrors::percentile(double q) const {
    if (nanPixels > 0 || sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
    double pos = q / 100.0 * double(sorted.size() - 1);
    size_t lo = size_t(std::floor(pos)), hi = std::min(lo + 1, sorted.size() - 1);
    double f = pos - double(lo);
    return double(sorted[lo]) + f * (double(sorted[hi]) - double(sorted[lo]));
}

double PixelErrors::fractionOver(double t) const {
    if (nanPixels > 0 || sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
    auto first = std::upper_bound(sorted.begin(), sorted.end(), float(t), [](float x, float v) { return double(x) < double(v); });
    // upper_bound on float(t) may land on values v with float(t) < v <= t (t not a float): count v > t exactly.
    while (first != sorted.end() && !(double(*first) > t)) ++first;
    while (first != sorted.begin() && double(*(first - 1)) > t) --first;
    return double(sorted.end() - first) / double(sorted.size());
}

void checkHighlightThreshold(double fraction, const std::string& name) {
    if (!(fraction > 0 && fraction <= 1)) core::fail(name + " " + std::to_string(fraction) + ": must be in (0, 1]");
}

void checkExposure(double stops, const std::string& name) {
    if (!std::isfinite(stops) || std::abs(stops) > 64)
        core::fail(name + " " + std::to_string(stops) + ": must be a finite number of stops from -64 to 64");
}

CompareOptions::Hdr parseHdr(const std::string& text, const std::string& name) {
    if (text == "auto") return CompareOptions::Hdr::Auto;
    if (text == "on") return CompareOptions::Hdr::On;
    if (text == "off") return CompareOptions::Hdr::Off;
    core::fail(name + " '" + text + "': must be auto, on or off");
}

std::string interiorCoverageNote(const CoverageSplit& coverage) {
    const CoveragePixel& p = coverage.examples.front();
    return std::to_string(coverage.interior) +
           " interior coverage pixels: one side sees another object or a farther surface of the "
           "same one where the other shows no outline nearby (not silhouette sampling: a hole when both images "
           "trace the same geometry; against an analytic reference a coarse mesh gives them too); "
           "first at (" + std::to_string(p.x) + ", " + std::to_string(p.y) + "): object " +
           std::to_string(p.refObject) + " in the reference, " + std::to_string(p.testObject) + " in the test";
}

Report compareImages(const core::Image& ref, const core::Image& test, const std::string& refName,
                     const std::string& testName, const CompareOptions& options) {
    if (ref.width != test.width || ref.height != test.height)
        core::fail(refName + " (" + sizeText(ref) + ") and " + testName + " (" + sizeText(test) +
                   "): the images differ in size");
    for (auto [im, name] : {std::pair{&ref, &refName}, std::pair{&test, &testName}})
        if (std::string why = layerProblem(*im, options.layer); !why.empty())
            core::fail(refName + " vs " + testName + ": " + *name + " has " + why);
    if (options.metrics.empty()) core::fail("compare: no metric asked for");

    Report rep;
    rep.reference = refName;
    rep.test = testName;
    rep.width = ref.width;
    rep.height = ref.height;
    rep.mask = options.mask;
    rep.layer = options.layer;

    RgbImage a = extractRgb(ref, options.layer, refName);
    RgbImage b = extractRgb(test, options.layer, testName);
    bool aSrgb = !ref.linear, bSrgb = !test.linear;
    if (aSrgb != bSrgb) {
        // An 8-bit sRGB file against a linear float one: compare in linear light.
        if (aSrgb) srgbToLinear(a);
        else srgbToLinear(b);
        rep.notes.push_back((aSrgb ? refName : testName) + " is 8-bit sRGB and " + (aSrgb ? testName : refName) +
                            " is linear: the sRGB values were decoded to linear before comparing");
        aSrgb = bSrgb = false;
    } else if (aSrgb) {
        rep.notes.push_back("both files are sRGB-encoded: metrics use the stored values; flip decodes them to linear");
    }
    // HDR-FLIP sees the linear images as rendered (its own exposure range); computed here, before
    // --exposure scales them, and averaged over the mask below.
    const bool linearInputs = !aSrgb && !bSrgb;
    const bool wantHdr = linearInputs && (options.hdr == CompareOptions::Hdr::On ||
                                          (options.hdr == CompareOptions::Hdr::Auto && (aboveOne(a) || aboveOne(b))));
    if (options.hdr == CompareOptions::Hdr::On && !linearInputs)
        rep.notes.push_back("hdr_flip needs linear inputs: both files are 8-bit sRGB, it was not computed");
    if (wantHdr) rep.hdrFlip = hdrFlip(a, b, options.tonemapper);
    if (options.exposure != 0) {
        if (aSrgb) {
            srgbToLinear(a);
            srgbToLinear(b);
            aSrgb = bSrgb = false;
            rep.notes.push_back("--exposure scales linear light: both sRGB files were decoded to linear first");
        }
        const float scale = float(std::exp2(options.exposure));
        for (RgbImage* im : {&a, &b})
            for (int c = 0; c < 3; ++c)
                for (float& v : im->plane(c)) v *= scale;
        rep.exposure = options.exposure;
    }

    // An object id that is NaN, inf, negative or not a whole number is no object: refused (it used to
    // read as 0, the background, and the masks were built from it without a word).
    for (auto [image, name] : {std::pair{&ref, &refName}, std::pair{&test, &testName}}) {
        int c = image->channelIndex("object.id");
        if (c < 0) continue;
        size_t n = size_t(image->width) * size_t(image->height), nc = image->channels.size(), bad = 0, first = 0;
        for (size_t i = 0; i < n; ++i) {
            float v = image->pixels[i * nc + size_t(c)];
            if (!(std::isfinite(v) && v >= 0 && v <= 16777216.f && v == std::floor(v)) && bad++ == 0) first = i;
        }
        if (bad)
            core::fail(*name + ": object.id holds " + std::to_string(bad) +
                       " values that are no object id (NaN, inf, negative or fractional), first at (" +
                       std::to_string(first % size_t(image->width)) + ", " + std::to_string(first / size_t(image->width)) + ")");
    }
    auto refIds = objectIds(ref), testIds = objectIds(test);
    Mask mask = buildMask(refIds ? &*refIds : nullptr, testIds ? &*testIds : nullptr, a.width, a.height,
                          options.mask);
    if (!options.objects.empty()) {
        if (!refIds) core::fail(refName + ": --object needs an object.id layer in the reference (an EXR of ray or raster)");
        if (mask.keep.empty()) mask.keep.assign(a.pixelCount(), 1);
        for (size_t i = 0; i < mask.keep.size(); ++i)
            mask.keep[i] = mask.keep[i] &&
                           std::find(options.objects.begin(), options.objects.end(), (*refIds)[i]) != options.objects.end();
        rep.objects = options.objects;
        for (uint32_t id : options.objects)
            rep.objectNames.push_back(id >= 1 && id <= options.objectNames.size() ? options.objectNames[id - 1] : "");
    }
    if (!options.maskImage.empty()) {
        if (options.maskImageWidth != a.width || options.maskImageHeight != a.height)
            core::fail(options.maskImageName + " (" + std::to_string(options.maskImageWidth) + "x" +
                       std::to_string(options.maskImageHeight) + "): --mask-image must be the size of the images (" +
                       sizeText(ref) + ")");
        if (mask.keep.empty()) mask.keep.assign(a.pixelCount(), 1);
        for (size_t i = 0; i < mask.keep.size(); ++i) mask.keep[i] = mask.keep[i] && options.maskImage[i];
    }
    if (options.mask != MaskMode::All && !mask.fromObjectIds)
        rep.notes.push_back(std::string("mask '") + toString(options.mask) +
                            "' needs an object.id layer in both files: every pixel was compared");
    rep.coverageMismatch = mask.coverageMismatch;
    rep.coverage = splitCoverage(ref, test);
    if (rep.coverage.interior > 0) rep.notes.push_back(interiorCoverageNote(rep.coverage));

    MetricOptions mo;
    mo.metrics = options.metrics;
    mo.refIsSrgb = aSrgb;
    mo.testIsSrgb = bSrgb;
    Metric mapMetric = contains(options.metrics, options.heatmapMetric) ? options.heatmapMetric : options.metrics[0];
    bool reuseFlip = options.keepMaps && mapMetric == Metric::Flip && contains(mo.metrics, Metric::Flip);
    if (reuseFlip) mo.metrics.erase(std::find(mo.metrics.begin(), mo.metrics.end(), Metric::Flip));
    rep.metrics = computeMetrics(a, b, mask, mo);
    // Identical means the same pixels and the same coverage: a test missing a whole object is equal to
    // the reference over the interior mask (the object's pixels are left out of it), never identical.
    if (rep.coverageMismatch > 0 || rep.coverage.interiorDepth > 0) rep.metrics.identical = false;
    if (options.keepMaps) {
        rep.errorMap = errorMap(a, b, mapMetric, mo);
        rep.mapMetric = mapMetric;
        // FLIP taken from the map must obey the rule computeMetrics applies: a NaN or inf anywhere in
        // either image makes it NaN (the map's colour steps would otherwise hide them).
        const bool nonFinite = rep.metrics.refNan + rep.metrics.refInf + rep.metrics.testNan + rep.metrics.testInf > 0;
        if (reuseFlip && rep.metrics.pixels > 0)
            rep.metrics.flip = nonFinite ? std::numeric_limits<double>::quiet_NaN() : maskedMean(rep.errorMap, mask);
    }
    rep.pixelErrors = pixelErrors(a, b, mask);
    if (rep.hdrFlip) {
        const bool nonFinite = rep.metrics.nonFinite() > 0;
        rep.hdrFlip->mean = nonFinite || rep.metrics.pixels == 0 ? std::numeric_limits<double>::quiet_NaN()
                                                                 : maskedMean(rep.hdrFlip->map, mask);
    }
    if (contains(options.metrics, Metric::Ssim) && !rep.metrics.ssim && rep.metrics.pixels > 0)
        rep.notes.push_back("ssim needs at least 11x11 pixels (its window) with masked pixels inside its 5-pixel border");
    if (rep.metrics.pixels == 0) rep.notes.push_back("the mask keeps no pixel: no metric is defined");
    for (auto [nan, inf, name] : {std::tuple{rep.metrics.refNan, rep.metrics.refInf, &refName},
                                  std::tuple{rep.metrics.testNan, rep.metrics.testInf, &testName}})
        if (nan + inf > 0)
            rep.notes.push_back(*name + " has " + std::to_string(nan) + " NaN and " + std::to_string(inf) +
                                " infinite pixels: the metrics that read them are NaN and fail any threshold");

    if (options.analyzeLayers) {
        for (const char* layer : {"specular", "diffuse"}) {
            if (!hasLayer(ref, layer) || !hasLayer(test, layer)) continue;
            RgbImage lr = extractRgb(ref, layer, refName), lt = extractRgb(test, layer, testName);
            AnalysisOptions ao = options.analysis;
            float wholeMax = 0;
            for (float v : luminance(lr))
                if (std::isfinite(v)) wholeMax = std::max(wholeMax, v);
            ao.floor = std::max(ao.floor, kHighlightFloor * double(wholeMax));
            LayerAnalysis an = analyzeLayer(lr, lt, mask, layer, ao);
            auto g3 = [](double v) {
                char buf[32];
                std::snprintf(buf, sizeof buf, "%.3g", v);
                return std::string(buf);
            };
            if (an.noHighlight && an.refMax > 0)
                rep.notes.push_back(std::string("no ") + layer + " highlight: the reference's " + layer + " maximum " +
                                    g3(an.refMax) + " is below " + g3(kHighlightFloor) +
                                    " x the whole image's (" + g3(double(wholeMax)) + "), float noise: loss 0");
            // A NaN or inf in the layer makes its loss untrustworthy: NaN (fails any condition), said.
            size_t nonFiniteLayer = 0;
            for (const RgbImage* im : {&lr, &lt})
                for (int ch = 0; ch < 3; ++ch)
                    for (float v : im->plane(ch)) nonFiniteLayer += !std::isfinite(v);
            if (nonFiniteLayer) {
                an.loss = std::numeric_limits<double>::quiet_NaN();
                rep.notes.push_back(std::string("the ") + layer + " layers hold " + std::to_string(nonFiniteLayer) +
                                    " NaN or infinite values: its loss is NaN");
            }
            (std::string(layer) == "specular" ? rep.specular : rep.diffuse) = std::move(an);
        }
    }
    if (options.keepMaps) {
        rep.refRgb = std::move(a);
        rep.testRgb = std::move(b);
        rep.refSrgb = aSrgb;
        rep.testSrgb = bSrgb;
        rep.maskUsed = std::move(mask);
    }
    return rep;
}

ImagePair readPair(const std::filesystem::path& ref, const std::filesystem::path& test, const CompareOptions& options) {
    // The two files are decoded at the same time: a PNG decodes on one core, so this halves the
    // read time on two cores. Each read keeps its own error; the reference's is reported first.
    ImagePair pair;
    std::vector<std::string> testNames;
    std::string testNamesProblem; // the test's names are never used
    std::exception_ptr errors[2];
    auto select = [&options](const std::vector<std::string>& names) { return channelsUsed(names, options.layer); };
    auto read = [&select](const std::filesystem::path& file, core::Image& image, std::vector<std::string>& names,
                          std::string* problem, std::exception_ptr& error) {
        try {
            image = core::readImage(file, select, names, problem);
        } catch (...) {
            error = std::current_exception();
        }
    };
    tbb::parallel_invoke([&] { read(ref, pair.ref, pair.refObjectNames, &pair.refNamesProblem, errors[0]); },
                         [&] { read(test, pair.test, testNames, &testNamesProblem, errors[1]); });
    for (const std::exception_ptr& error : errors) {
        if (!error) continue;
        try {
            std::rethrow_exception(error);
        } catch (const core::Error& e) {
            throw core::Error("cannot compare " + ref.string() + " with " + test.string() + ": " + e.what(),
                              e.exitCode());
        }
    }
    return pair;
}

Report compareFiles(const std::filesystem::path& ref, const std::filesystem::path& test,
                    const CompareOptions& options) {
    ImagePair pair = readPair(ref, test, options);
    CompareOptions o = options;
    if (o.objectNames.empty()) o.objectNames = pair.refObjectNames;
    return compareImages(pair.ref, pair.test, ref.string(), test.string(), o);
}

std::vector<uint32_t> parseObjectItems(const std::vector<std::string>& items, const std::vector<std::string>& names,
                                       const std::string& file, const std::vector<uint32_t>& shown,
                                       const std::string& namesProblem) {
    // The objects a message lists: at most kListed, then how many more (a file may name 12,000).
    constexpr size_t kListed = 20;
    std::string known;
    for (size_t i = 0; i < names.size() && i < kListed; ++i)
        known += (i ? ", " : "") + std::to_string(i + 1) + " " + core::printableName(names[i]);
    if (names.size() > kListed) known += ", ... (" + std::to_string(names.size() - kListed) + " more)";
    const std::string objects = !namesProblem.empty() ? " (the names are unreadable: " + namesProblem + "; give ids)"
                                : names.empty()       ? " (it names no objects: give ids)"
                                                      : " (objects: " + known + ")";
    std::vector<uint32_t> ids;
    for (const std::string& raw : items) {
        std::string item = raw;
        item.erase(0, item.find_first_not_of(" \t"));
        item.erase(item.find_last_not_of(" \t") + 1);
        const std::string shownItem = core::printableName(item);
        if (item.empty()) core::fail(file + ": --object: an empty item");
        std::vector<uint32_t> matched;
        if (item.find_first_not_of("0123456789") == std::string::npos) {
            if (item.size() > 8 || std::stoul(item) == 0 || std::stoul(item) > 16777216)
                core::fail(file + ": --object '" + item + "': an object id is from 1 to 16777216");
            const uint32_t id = uint32_t(std::stoul(item));
            // The object.id layer is the truth: an id it shows is an object even past the names.
            if (!names.empty() && id > names.size() && std::find(shown.begin(), shown.end(), id) == shown.end())
                core::fail(file + ": --object " + item + ": the scene has " + std::to_string(names.size()) +
                           (names.size() == 1 ? " object" : " objects") + " and its object.id shows no id " + item + objects);
            matched.push_back(id);
        } else {
            for (size_t i = 0; i < names.size(); ++i)
                if (names[i] == item) matched.push_back(uint32_t(i) + 1);
            if (matched.empty()) core::fail(file + ": --object '" + shownItem + "': no object of that name" + objects);
            if (matched.size() > 1) {
                std::string list;
                for (uint32_t id : matched) list += (list.empty() ? "" : ", ") + std::to_string(id);
                core::fail(file + ": --object '" + shownItem + "': several objects have that name (ids " + list +
                           "): give ids");
            }
        }
        for (uint32_t id : matched)
            if (std::find(ids.begin(), ids.end(), id) == ids.end()) ids.push_back(id);
    }
    return ids;
}

std::vector<uint32_t> parseObjectList(const std::string& list, const std::vector<std::string>& names,
                                      const std::string& file, const std::vector<uint32_t>& shown,
                                      const std::string& namesProblem) {
    std::vector<std::string> items;
    for (size_t start = 0;;) {
        size_t end = list.find(',', start);
        items.push_back(list.substr(start, end == std::string::npos ? std::string::npos : end - start));
        if (end == std::string::npos) break;
        start = end + 1;
    }
    return parseObjectItems(items, names, file, shown, namesProblem);
}

std::vector<Report> compareEachObject(const core::Image& ref, const core::Image& test, const std::string& refName,
                                      const std::string& testName, const CompareOptions& options) {
    auto ids = objectIds(ref);
    if (!ids) core::fail(refName + ": --per-object needs an object.id layer in the reference (an EXR of ray or raster)");
    std::vector<uint32_t> seen;
    for (uint32_t id : *ids)
        if (id != 0 && (options.objects.empty() ||
                        std::find(options.objects.begin(), options.objects.end(), id) != options.objects.end()))
            seen.push_back(id);
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    std::vector<Report> reports;
    for (uint32_t id : seen) {
        CompareOptions o = options;
        o.objects = {id};
        reports.push_back(compareImages(ref, test, refName, testName, o));
    }
    return reports;
}

namespace {

nlohmann::ordered_json number(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); }

nlohmann::ordered_json analysisJson(const LayerAnalysis& an) {
    nlohmann::ordered_json j;
    j["layer"] = an.layer;
    j["threshold"] = an.threshold;
    j["reference_max"] = number(an.refMax);
    j["highlight_pixels"] = an.highlightPixels;
    j["reference_energy"] = number(an.refEnergy);
    j["test_energy"] = number(an.testEnergy);
    j["loss"] = number(an.loss);
    j["highlights_missed"] = an.highlightsMissed;
    nlohmann::ordered_json hs = nlohmann::ordered_json::array();
    for (const Highlight& h : an.highlights) {
        hs.push_back({{"centroid", {number(h.centroidX), number(h.centroidY)}},
                      {"area", h.area},
                      {"reference_peak", number(h.refPeak)},
                      {"test_peak", number(h.testPeak)},
                      {"energy_lost", number(h.energyLost)},
                      {"missed", h.missed}});
        if (h.vertices >= 0) hs.back()["vertices"] = h.vertices; // only where the mesh was counted
    }
    j["highlights"] = hs;
    return j;
}

using core::fmt;


nlohmann::ordered_json reportJson(const Report& report, const Judgement* judgement) {
    nlohmann::ordered_json j;
    j["reference"] = report.reference;
    j["test"] = report.test;
    if (!report.objects.empty()) {
        nlohmann::ordered_json os = nlohmann::ordered_json::array();
        for (size_t i = 0; i < report.objects.size(); ++i)
            os.push_back({{"id", report.objects[i]},
                          {"name", report.objectNames[i].empty() ? nlohmann::ordered_json(nullptr)
                                                                 : nlohmann::ordered_json(report.objectNames[i])}});
        j["objects"] = os;
    }
    j["width"] = report.width;
    j["height"] = report.height;
    j["pixels"] = report.metrics.pixels;
    j["mask"] = toString(report.mask);
    j["layer"] = report.layer.empty() ? "total" : report.layer;
    nlohmann::ordered_json m = nlohmann::ordered_json::object();
    for (Metric metric : allMetrics())
        if (auto v = report.metrics.get(metric)) m[toString(metric)] = number(*v);
    if (report.hdrFlip) m["hdr_flip"] = number(report.hdrFlip->mean);
    m["p99"] = number(report.pixelErrors.percentile(99));
    m["p999"] = number(report.pixelErrors.percentile(99.9));
    j["metrics"] = m;
    if (report.hdrFlip)
        j["hdr_flip"] = {{"tonemapper", toString(report.hdrFlip->tonemapper)},
                         {"start_exposure", number(report.hdrFlip->range.start)},
                         {"stop_exposure", number(report.hdrFlip->range.stop)},
                         {"exposures", report.hdrFlip->range.count}};
    j["exposure"] = report.exposure;
    const PixelErrors& pe = report.pixelErrors;
    if (pe.worstX >= 0)
        j["largest_error"] = {{"x", pe.worstX},
                              {"y", pe.worstY},
                              {"error", number(pe.worst)},
                              {"reference", {number(pe.worstRef[0]), number(pe.worstRef[1]), number(pe.worstRef[2])}},
                              {"test", {number(pe.worstTest[0]), number(pe.worstTest[1]), number(pe.worstTest[2])}}};
    else
        j["largest_error"] = nullptr;
    j["nan_error_pixels"] = pe.nanPixels;
    j["identical"] = report.metrics.identical;
    // Coverage needs object ids in both images: without them it was not measured (null, not 0).
    const bool covered = report.coverage.fromObjectIds;
    auto count = [&](size_t v) { return covered ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr); };
    j["coverage_mismatch"] = count(report.coverageMismatch);
    j["coverage_silhouette"] = count(report.coverage.silhouette);
    j["coverage_interior"] = count(report.coverage.interior);
    j["coverage_interior_depth"] = count(report.coverage.interiorDepth);
    nlohmann::ordered_json ex = nlohmann::ordered_json::array();
    for (const CoveragePixel& p : report.coverage.examples)
        ex.push_back({{"x", p.x},
                      {"y", p.y},
                      {"reference_object", p.refObject},
                      {"test_object", p.testObject},
                      {"reference_depth", number(p.refDepth)},
                      {"test_depth", number(p.testDepth)}});
    j["coverage_interior_examples"] = ex;
    j["non_finite"] = {{"reference_nan", report.metrics.refNan}, {"reference_inf", report.metrics.refInf},
                       {"test_nan", report.metrics.testNan}, {"test_inf", report.metrics.testInf}};
    j["notes"] = report.notes;
    if (report.specular) {
        j["specular_loss"] = number(report.specular->loss);
        j["highlights_missed"] = report.specular->highlightsMissed;
        j["specular"] = analysisJson(*report.specular);
    }
    if (report.diffuse) {
        j["diffuse_loss"] = number(report.diffuse->loss);
        j["diffuse"] = analysisJson(*report.diffuse);
    }
    if (judgement) {
        j["verdict"] = judgement->verdict == Verdict::None ? "NOT_JUDGED" : toString(judgement->verdict);
        nlohmann::ordered_json cs = nlohmann::ordered_json::array();
        for (const ConditionResult& r : judgement->results)
            cs.push_back({{"condition", r.condition.text},
                          {"kind", r.condition.fail ? "fail" : "warn"},
                          {"metric", r.condition.name()},
                          {"value", number(r.value)},
                          {"triggered", r.triggered}});
        j["conditions"] = cs;
    }
    return j;
}

const char* verdictKey(Verdict v) { return v == Verdict::None ? "NOT_JUDGED" : toString(v); }

std::string objectLabel(const Report& r) {
    std::string label;
    for (size_t i = 0; i < r.objects.size(); ++i) {
        if (i) label += ", ";
        label += std::to_string(r.objects[i]);
        if (!r.objectNames[i].empty()) label.append(" ").append(core::printableName(r.objectNames[i]));
    }
    return label;
}

} // namespace

std::string toJson(const Report& report, const Judgement* judgement, int indent) {
    return reportJson(report, judgement).dump(indent) + "\n";
}

Verdict worstVerdict(const std::vector<Judgement>& judgements) {
    Verdict v = Verdict::None;
    for (const Judgement& j : judgements) v = std::max(v, j.verdict); // None < Pass < Warn < Fail
    return v;
}

std::string perObjectJson(const Report& whole, const std::vector<Report>& objects,
                          const std::vector<Judgement>& judgements, int indent) {
    nlohmann::ordered_json j = reportJson(whole, nullptr);
    nlohmann::ordered_json per = nlohmann::ordered_json::array();
    for (size_t i = 0; i < objects.size(); ++i) per.push_back(reportJson(objects[i], &judgements[i]));
    j["per_object"] = per;
    j["verdict"] = verdictKey(worstVerdict(judgements));
    return j.dump(indent) + "\n";
}

namespace {

// One row of the per-object and batch tables, the conditions it triggered below it.
void tableRow(std::ostringstream& out, std::string label, const Report& r, const Judgement& judgement) {
    auto cell = [](std::string t, size_t width) {
        t.resize(std::max(t.size(), width), ' ');
        return t;
    };
    auto num = [&](std::optional<double> v, const char* f) {
        return cell(v ? (std::isnan(*v) ? std::string("nan") : fmt(f, *v)) : std::string("-"), 10);
    };
    out << cell(std::move(label), 22) << "  " << cell(std::to_string(r.metrics.pixels), 10) << "  "
        << num(r.metrics.get(Metric::Mae), "%.6f") << " " << num(r.metrics.get(Metric::Psnr), "%.4f") << " "
        << num(r.metrics.get(Metric::Flip), "%.6f") << " " << num(r.pixelErrors.percentile(99), "%.6f") << " "
        << num(r.specular ? std::optional<double>(r.specular->loss) : std::nullopt, "%.4f") << " "
        << cell(r.specular ? std::to_string(r.specular->highlightsMissed) : "-", 6) << "  "
        << toString(judgement.verdict) << "\n";
    for (const ConditionResult& c : judgement.results)
        if (c.triggered)
            out << "  " << (c.condition.fail ? "fail-on " : "warn-on ") << c.condition.text << ": " << c.condition.name()
                << " = " << (std::isnan(c.value) ? std::string("nan (untrusted: fails)") : fmt("%.6g", c.value))
                << (c.condition.fail ? "  FAILED" : "  WARNED") << "\n";
}

void tableHeader(std::ostringstream& out, const char* first) {
    std::string head = first;
    head.resize(24, ' ');
    out << head << "pixels      mae        psnr       flip       p99        spec_loss  missed  verdict\n";
}

void verdictLine(std::ostringstream& out, Verdict v) {
    out << (v == Verdict::None ? "NOT JUDGED (no --fail-on/--warn-on condition)" : toString(v)) << "\n";
}

} // namespace

std::string perObjectSummary(const Report& whole, const std::vector<Report>& objects,
                             const std::vector<Judgement>& judgements) {
    std::ostringstream out;
    out << summary(whole, nullptr);
    out << "per object (each judged on its own pixels; highlights relative to its own maximum):\n";
    tableHeader(out, "object");
    for (size_t i = 0; i < objects.size(); ++i) tableRow(out, objectLabel(objects[i]), objects[i], judgements[i]);
    verdictLine(out, worstVerdict(judgements));
    return out.str();
}

std::string batchJson(const std::string& batchFile, const std::vector<std::string>& names,
                      const std::vector<Report>& reports, const std::vector<Judgement>& judgements, int indent) {
    nlohmann::ordered_json j;
    j["batch"] = batchFile;
    nlohmann::ordered_json cs = nlohmann::ordered_json::array();
    for (size_t i = 0; i < reports.size(); ++i) {
        nlohmann::ordered_json entry;
        entry["name"] = names[i];
        entry.update(reportJson(reports[i], &judgements[i]));
        cs.push_back(entry);
    }
    j["comparisons"] = cs;
    j["verdict"] = verdictKey(worstVerdict(judgements));
    return j.dump(indent) + "\n";
}

std::string batchSummary(const std::vector<std::string>& names, const std::vector<Report>& reports,
                         const std::vector<Judgement>& judgements) {
    std::ostringstream out;
    tableHeader(out, "comparison");
    for (size_t i = 0; i < reports.size(); ++i) tableRow(out, core::printableName(names[i]), reports[i], judgements[i]);
    // NOT JUDGED is never a pass: a batch that holds such entries says how many, so that exit 0
    // reads as "nothing failed", not "everything passed".
    size_t notJudged = size_t(std::count_if(judgements.begin(), judgements.end(),
                                            [](const Judgement& j) { return j.verdict == Verdict::None; }));
    if (notJudged > 0 && notJudged < judgements.size())
        out << notJudged << " of " << judgements.size()
            << " comparisons not judged (no condition): the verdict covers the others only\n";
    verdictLine(out, worstVerdict(judgements));
    return out.str();
}

std::string summary(const Report& report, const Judgement* judgement) {
    std::ostringstream out;
    out << "reference  " << report.reference << "\n";
    out << "test       " << report.test << "\n";
    out << "size       " << report.width << " x " << report.height << ", layer "
        << (report.layer.empty() ? "total" : report.layer) << "\n";
    out << "mask       " << toString(report.mask) << ": " << report.metrics.pixels << " pixels, ";
    if (report.coverage.fromObjectIds)
        out << "coverage mismatch " << report.coverageMismatch << " (object ids differ; " << report.coverage.silhouette
            << " of them in the silhouette band), interior mismatch " << report.coverage.interior << " ("
            << report.coverage.interior - report.coverage.interiorDepth << " another object, "
            << report.coverage.interiorDepth << " the same object's surface > 2% farther; away from any outline)\n";
    else
        out << "coverage not measured (it needs an object.id layer in both images)\n";
    if (!report.objects.empty()) out << "objects    " << objectLabel(report) << " (pixels of the reference's object.id)\n";
    for (const std::string& note : report.notes) out << "note       " << note << "\n";
    for (Metric metric : allMetrics()) {
        auto v = report.metrics.get(metric);
        if (!v) continue;
        std::string name = toString(metric);
        name.resize(11, ' ');
        std::string value;
        if (std::isnan(*v)) value = "nan (NaN or inf in the inputs)";
        else if (metric == Metric::Psnr && std::isinf(*v))
            value = report.metrics.identical ? "inf dB (identical)" : "inf dB (equal over the mask, coverage differs)";
        else if (metric == Metric::Psnr) value = fmt("%.4f dB", *v);
        else value = fmt("%.6f", *v);
        out << name << value << "\n";
    }
    if (report.hdrFlip)
        out << "hdr_flip   " << fmt("%.6f", report.hdrFlip->mean) << " (" << toString(report.hdrFlip->tonemapper)
            << ", exposures " << fmt("%.4f", report.hdrFlip->range.start) << " to "
            << fmt("%.4f", report.hdrFlip->range.stop) << " in " << report.hdrFlip->range.count << ")\n";
    const PixelErrors& pe = report.pixelErrors;
    out << "p99        " << fmt("%.6f", pe.percentile(99)) << ", p999 " << fmt("%.6f", pe.percentile(99.9))
        << " (largest channel error per pixel)\n";
    if (pe.worstX >= 0)
        out << "largest    " << fmt("%.6f", pe.worst) << " at (" << pe.worstX << ", " << pe.worstY << "): reference ("
            << fmt("%.4g", pe.worstRef[0]) << ", " << fmt("%.4g", pe.worstRef[1]) << ", " << fmt("%.4g", pe.worstRef[2])
            << "), test (" << fmt("%.4g", pe.worstTest[0]) << ", " << fmt("%.4g", pe.worstTest[1]) << ", "
            << fmt("%.4g", pe.worstTest[2]) << ")\n";
    for (const auto* an : {report.specular ? &*report.specular : nullptr, report.diffuse ? &*report.diffuse : nullptr}) {
        if (!an) continue;
        std::string name = an->layer;
        name.resize(11, ' ');
        out << name << "loss " << fmt("%.4f", an->loss) << ", " << an->highlights.size() << " highlights ("
            << an->highlightPixels << " pixels >= " << fmt("%g", an->threshold) << " x max), missed "
            << an->highlightsMissed << "\n";
    }
    if (judgement) {
        for (const ConditionResult& r : judgement->results)
            out << (r.condition.fail ? "fail-on    " : "warn-on    ") << r.condition.text << ": " << r.condition.name()
                << " = " << (std::isnan(r.value) ? std::string("nan (untrusted: fails)") : fmt("%.6g", r.value))
                << (r.triggered ? (r.condition.fail ? "  FAILED" : "  WARNED") : "  ok") << "\n";
        out << (judgement->verdict == Verdict::None ? "NOT JUDGED (no --fail-on/--warn-on condition)"
                                                    : toString(judgement->verdict))
            << "\n";
    }
    return out.str();
}

namespace {

std::string mapLabel(Metric m) {
    switch (m) {
    case Metric::Mae: return "abs error";
    case Metric::Rmse:
    case Metric::Psnr: return "sq error";
    case Metric::MaxAbs: return "max abs";
    case Metric::Ssim: return "1 - ssim";
    case Metric::Flip: return "flip";
    }
    return "";
}

void requireMaps(const Report& report) {
    if (report.errorMap.empty() || report.refRgb.r.empty())
        core::fail("internal: the report was made without keepMaps");
}

} // namespace

void writeHeatmap(const Report& report, const std::filesystem::path& file) {
    requireMaps(report);
    // FLIP and 1 - SSIM live in [0, 1]: a fixed scale keeps heat maps of different images comparable.
    float maxValue = report.mapMetric == Metric::Flip || report.mapMetric == Metric::Ssim ? 1.0f : 0.0f;
    core::writeImage(heatmap(report.errorMap, report.width, report.height, maxValue, mapLabel(report.mapMetric)), file);
}

void writeSignedMap(const Report& report, const std::filesystem::path& file) {
    requireMaps(report);
    core::writeImage(signedMap(report.refRgb, report.testRgb), file);
}

void writeMontage(const Report& report, const std::filesystem::path& file) {
    requireMaps(report);
    float maxValue = report.mapMetric == Metric::Flip || report.mapMetric == Metric::Ssim ? 1.0f : 0.0f;
    core::Image error = heatmap(report.errorMap, report.width, report.height, maxValue, mapLabel(report.mapMetric));
    core::writeImage(montage(displayImage(report.refRgb, report.refSrgb), displayImage(report.testRgb, report.testSrgb),
                             error, "reference", "test", std::string("error: ") + mapLabel(report.mapMetric)),
                     file);
}

void writeLostEnergyMap(const LayerAnalysis& analysis, const std::filesystem::path& file) {
    core::writeImage(heatmap(analysis.lostEnergy, analysis.width, analysis.height, 0.0f, analysis.layer + " lost"), file);
}

} // namespace cmp
