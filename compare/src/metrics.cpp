// The pixel metrics of docs/cli.md: mae, rmse, psnr, max_abs (one parallel pass), the masks built
// from object ids, and the per-pixel error maps behind the heat maps. SSIM and FLIP live in ssim.cpp
// and flip.cpp.
#include "cmp/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "core/enum_parse.h"
#include "core/error.h"
#include "core/texture.h"

namespace cmp {

namespace {

// The option and report names, in the order docs/cli.md lists them (allMetrics' order).
constexpr core::EnumName<Metric> kMetricNames[] = {{Metric::Mae, "mae"},   {Metric::Rmse, "rmse"},
                                                   {Metric::Psnr, "psnr"}, {Metric::MaxAbs, "max_abs"},
                                                   {Metric::Ssim, "ssim"}, {Metric::Flip, "flip"}};
constexpr core::EnumName<MaskMode> kMaskModeNames[] = {
    {MaskMode::All, "all"}, {MaskMode::Covered, "covered"}, {MaskMode::Interior, "interior"}};

} // namespace

const char* toString(Metric metric) { return core::nameOf(kMetricNames, metric); }

Metric parseMetric(const std::string& name) {
    return core::valueOrFail(kMetricNames, name, "unknown metric '" + name + "'");
}

std::vector<Metric> parseMetricList(const std::string& list) {
    std::vector<Metric> out;
    size_t start = 0;
    while (start <= list.size()) {
        size_t comma = list.find(',', start);
        if (comma == std::string::npos) comma = list.size();
        std::string name = list.substr(start, comma - start);
        if (name.empty()) core::fail("--metric: empty name in '" + list + "' (a comma-separated list)");
        Metric m = parseMetric(name);
        if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
        start = comma + 1;
    }
    return out;
}

const std::vector<Metric>& allMetrics() {
    static const std::vector<Metric> all = [] {
        std::vector<Metric> metrics;
        for (const auto& e : kMetricNames) metrics.push_back(e.value);
        return metrics;
    }();
    return all;
}

bool higherIsBetter(Metric metric) { return metric == Metric::Psnr || metric == Metric::Ssim; }

const char* toString(MaskMode mode) { return core::nameOf(kMaskModeNames, mode); }

MaskMode parseMaskMode(const std::string& name) {
    return core::valueOrFail(kMaskModeNames, name, "unknown mask '" + name + "'");
}

namespace {

int findChannel(const std::vector<std::string>& names, const std::string& name) {
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) return int(i);
    return -1;
}
int findChannel(const core::Image& image, const std::string& name) { return findChannel(image.channels, name); }

// The channels that belong to no layer (no '.'), alpha excepted: a grey PNG's "Y", unnamed ones.
std::vector<int> plainChannels(const std::vector<std::string>& names) {
    std::vector<int> plain;
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i].find('.') == std::string::npos && names[i] != "A") plain.push_back(int(i));
    return plain;
}

// The one-channel layers compared as grey: depth.Z, object.id, and a layer's lone Y, X, U or V.
constexpr const char* kSingleSuffixes[] = {".Z", ".id", ".Y", ".X", ".U", ".V"};

// The channel indices of `layer`'s RGB, or {-1, -1, -1} (see layerProblem for why).
std::array<int, 3> layerChannels(const std::vector<std::string>& names, const std::string& layer) {
    if (layer.empty() || layer == "color") {
        std::array<int, 3> idx = {findChannel(names, "R"), findChannel(names, "G"), findChannel(names, "B")};
        if (idx[0] >= 0 && idx[1] >= 0 && idx[2] >= 0) return idx;
        // Files without named RGB (a grey PNG reads as "Y", or unnamed channels): the first three
        // channels that belong to no layer, or a single one replicated. Two would leave the choice
        // of one unsaid: refused (layerProblem).
        std::vector<int> plain = plainChannels(names);
        if (plain.size() >= 3) return {plain[0], plain[1], plain[2]};
        if (plain.size() == 1) return {plain[0], plain[0], plain[0]};
        return {-1, -1, -1};
    }
    std::array<int, 3> idx = {findChannel(names, layer + ".R"), findChannel(names, layer + ".G"),
                              findChannel(names, layer + ".B")};
    if (idx[0] >= 0 && idx[1] >= 0 && idx[2] >= 0) return idx;
    // A vector layer (normal.X, normal.Y, normal.Z) is compared as its three components.
    idx = {findChannel(names, layer + ".X"), findChannel(names, layer + ".Y"), findChannel(names, layer + ".Z")};
    if (idx[0] >= 0 && idx[1] >= 0 && idx[2] >= 0) return idx;
    std::vector<int> single;
    for (const char* suffix : kSingleSuffixes)
        if (int c = findChannel(names, layer + suffix); c >= 0) single.push_back(c);
    if (single.size() == 1) return {single[0], single[0], single[0]};
    return {-1, -1, -1};
}

std::string channelList(const std::vector<std::string>& names, const std::vector<int>& idx) {
    std::string s;
    for (int i : idx) s += (s.empty() ? "" : ", ") + names[size_t(i)];
    return s;
}

} // namespace

std::string layerProblem(const core::Image& image, const std::string& layer) {
    const std::vector<std::string>& names = image.channels;
    if (layerChannels(names, layer)[0] >= 0) return "";
    if (layer.empty() || layer == "color") {
        std::vector<int> plain = plainChannels(names);
        if (plain.size() == 2)
            return "2 colour channels (" + channelList(names, plain) +
                   ") where compare needs 1 (grey) or 3 (R, G, B); pass --layer to pick a layer";
        return "no RGB channels";
    }
    std::vector<int> single;
    for (const char* suffix : kSingleSuffixes)
        if (int c = findChannel(names, layer + suffix); c >= 0) single.push_back(c);
    if (single.size() > 1)
        return "a layer '" + layer + "' of " + std::to_string(single.size()) + " channels (" +
               channelList(names, single) + ") where compare needs 1 (grey) or 3 (R, G, B)";
    return "no layer '" + layer + "'";
}

bool hasLayer(const core::Image& image, const std::string& layer) {
    return layerChannels(image.channels, layer)[0] >= 0;
}

std::vector<int> channelsUsed(const std::vector<std::string>& names, const std::string& layer) {
    std::vector<int> used;
    auto add = [&](const std::string& l) {
        for (int c : layerChannels(names, l))
            if (c >= 0) used.push_back(c);
    };
    add(layer);
    // A layer compare cannot use is read whole, so that layerProblem can say what is wrong with it
    // (two channels, say) instead of "no layer".
    if (!layer.empty() && layerChannels(names, layer)[0] < 0)
        for (size_t i = 0; i < names.size(); ++i)
            if (names[i].rfind(layer + ".", 0) == 0) used.push_back(int(i));
    add("specular");
    add("diffuse");
    // The coverage split reads object ids and, where both files have it, depth (farther surfaces).
    for (const char* layer : {"object.id", "depth.Z"})
        if (int c = findChannel(names, layer); c >= 0) used.push_back(c);
    // Enough for layerProblem to tell what is wrong with a file that has none of these.
    if (used.empty()) {
        std::vector<int> plain = plainChannels(names);
        used.insert(used.end(), plain.begin(), plain.begin() + std::min<size_t>(plain.size(), 3));
        std::string prefix = layer + ".";
        for (size_t i = 0; i < names.size() && !layer.empty(); ++i)
            if (names[i].rfind(prefix, 0) == 0) used.push_back(int(i));
    }
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    return used;
}

RgbImage extractRgb(const core::Image& image, const std::string& layer, const std::string& displayName) {
    auto idx = layerChannels(image.channels, layer);
    if (idx[0] < 0) core::fail(displayName + ": " + layerProblem(image, layer));
    RgbImage out;
    out.width = image.width;
    out.height = image.height;
    size_t n = out.pixelCount(), nc = image.channels.size();
    SD_CHECK(image.pixels.size() == n * nc);
    out.r.resize(n);
    out.g.resize(n);
    out.b.resize(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            const float* p = &image.pixels[i * nc];
            out.r[i] = p[idx[0]];
            out.g[i] = p[idx[1]];
            out.b[i] = p[idx[2]];
        }
    });
    return out;
}

float srgbToLinear(float c) { return core::srgbToLinear(c); }

const SrgbCodes& srgbCodes() {
    static const SrgbCodes codes = [] {
        SrgbCodes c{};
        for (int k = 0; k < 256; ++k) {
            c.divided[size_t(k)] = float(k) / 255.0f;
            c.multiplied[size_t(k)] = float(k) * (1.0f / 255.0f);
            c.linear[size_t(k)] = srgbToLinear(c.divided[size_t(k)]);
        }
        return c;
    }();
    return codes;
}

void srgbToLinear(RgbImage& image) {
    // 8-bit inputs have 256 distinct values: a table keeps the decode exact and cheap; other values
    // go through the formula.
    const SrgbCodes& codes = srgbCodes();
    for (int c = 0; c < 3; ++c) {
        auto& p = image.plane(c);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, p.size(), 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
            for (size_t i = range.begin(); i < range.end(); ++i) {
                int k = codes.codeOf(p[i]);
                p[i] = k >= 0 ? codes.linear[size_t(k)] : srgbToLinear(p[i]);
            }
        });
    }
}

size_t Mask::count() const {
    if (keep.empty()) return size_t(width) * size_t(height);
    size_t n = 0;
    for (uint8_t k : keep) n += k != 0;
    return n;
}

std::optional<std::vector<uint32_t>> objectIds(const core::Image& image) {
    int c = findChannel(image, "object.id");
    if (c < 0) return std::nullopt;
    size_t n = size_t(image.width) * size_t(image.height), nc = image.channels.size();
    std::vector<uint32_t> ids(n);
    for (size_t i = 0; i < n; ++i) {
        float v = image.pixels[i * nc + size_t(c)];
        ids[i] = v > 0 ? uint32_t(std::lround(v)) : 0u;
    }
    return ids;
}

Mask buildMask(const std::vector<uint32_t>* refIds, const std::vector<uint32_t>* testIds, int width,
               int height, MaskMode mode) {
    Mask mask;
    mask.width = width;
    mask.height = height;
    if (!refIds || !testIds) return mask;
    size_t n = size_t(width) * size_t(height);
    SD_CHECK(refIds->size() == n && testIds->size() == n);
    mask.fromObjectIds = true;
    const auto& a = *refIds;
    const auto& b = *testIds;
    for (size_t i = 0; i < n; ++i) mask.coverageMismatch += a[i] != b[i];
    if (mode == MaskMode::All) return mask;
    mask.keep.assign(n, 0);
    tbb::parallel_for(0, height, [&](int y) {
        for (int x = 0; x < width; ++x) {
            size_t i = size_t(y) * width + x;
            bool keep = a[i] == b[i];
            if (keep && mode == MaskMode::Interior) {
                // Drop the 1-pixel band on both sides of every change of object, in either image,
                // so silhouette aliasing never counts as shading error.
                for (int dy = -1; dy <= 1 && keep; ++dy)
                    for (int dx = -1; dx <= 1 && keep; ++dx) {
                        int nx = x + dx, ny = y + dy;
                        if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
                        size_t j = size_t(ny) * width + nx;
                        if (a[j] != a[i] || b[j] != b[i]) keep = false;
                    }
            }
            mask.keep[i] = keep ? 1 : 0;
        }
    });
    return mask;
}

std::optional<double> Metrics::get(Metric metric) const {
    switch (metric) {
    case Metric::Mae: return mae;
    case Metric::Rmse: return rmse;
    case Metric::Psnr: return psnr;
    case Metric::MaxAbs: return maxAbs;
    case Metric::Ssim: return ssim;
    case Metric::Flip: return flip;
    }
    return std::nullopt;
}

namespace {

struct Sums {
    double abs = 0, sq = 0, max = 0;
    size_t pixels = 0;
    size_t refNan = 0, refInf = 0, testNan = 0, testInf = 0; // whole image
    size_t maskedNonFinite = 0;                              // pixels of the mask, either image
};

// 0 finite, 1 NaN, 2 inf: the worst value of the pixel's three channels (NaN before inf).
int nonFiniteKind(float r, float g, float b) {
    if (std::isnan(r) || std::isnan(g) || std::isnan(b)) return 1;
    if (std::isinf(r) || std::isinf(g) || std::isinf(b)) return 2;
    return 0;
}

// One pass over the mask: sum |d|, sum d^2 and max |d| over the three channels, and the pixels
// holding NaN or inf. Every reduction of the comparator is tbb::parallel_deterministic_reduce: the
// same splits and joins on every run, so the sums, and the report, are the same to the last bit
// from run to run.
Sums differenceSums(const RgbImage& ref, const RgbImage& test, const Mask& mask) {
    size_t n = ref.pixelCount();
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<size_t>(0, n, 1 << 15), Sums{},
        [&](const tbb::blocked_range<size_t>& range, Sums s) {
            // Per-chunk float partial sums are exact enough (<= 32k terms) and let the loop vectorize;
            // the chunks are added in double.
            double absSum = 0, sqSum = 0;
            float maxAbs = float(s.max);
            size_t count = 0;
            for (size_t i = range.begin(); i < range.end(); ++i) {
                const int kr = nonFiniteKind(ref.r[i], ref.g[i], ref.b[i]);
                const int kt = nonFiniteKind(test.r[i], test.g[i], test.b[i]);
                if (kr) ++(kr == 1 ? s.refNan : s.refInf);
                if (kt) ++(kt == 1 ? s.testNan : s.testInf);
                if (!mask.kept(i)) continue;
                s.maskedNonFinite += (kr || kt) ? 1 : 0;
                float dr = test.r[i] - ref.r[i], dg = test.g[i] - ref.g[i], db = test.b[i] - ref.b[i];
                double ar = std::fabs(double(dr)), ag = std::fabs(double(dg)), ab = std::fabs(double(db));
                absSum += ar + ag + ab;
                sqSum += ar * ar + ag * ag + ab * ab;
                // std::max drops a NaN; the NaN is counted below and makes every metric NaN.
                maxAbs = std::max({maxAbs, std::fabs(dr), std::fabs(dg), std::fabs(db)});
                ++count;
            }
            s.abs += absSum;
            s.sq += sqSum;
            s.max = maxAbs;
            s.pixels += count;
            return s;
        },
        [](Sums a, const Sums& b) {
            a.abs += b.abs;
            a.sq += b.sq;
            a.max = std::max(a.max, b.max);
            a.pixels += b.pixels;
            a.refNan += b.refNan;
            a.refInf += b.refInf;
            a.testNan += b.testNan;
            a.testInf += b.testInf;
            a.maskedNonFinite += b.maskedNonFinite;
            return a;
        });
}

bool wants(const MetricOptions& o, Metric m) {
    return std::find(o.metrics.begin(), o.metrics.end(), m) != o.metrics.end();
}

} // namespace

double defaultPixelsPerDegree() { return 0.7 * 3840.0 / 0.7 * M_PI / 180.0; }

Metrics computeMetrics(const RgbImage& ref, const RgbImage& test, const Mask& mask,
                       const MetricOptions& options) {
    SD_CHECK(ref.width == test.width && ref.height == test.height);
    SD_CHECK(mask.keep.empty() || mask.keep.size() == ref.pixelCount());
    Metrics m;
    Sums s = differenceSums(ref, test, mask);
    m.pixels = s.pixels;
    m.refNan = s.refNan;
    m.refInf = s.refInf;
    m.testNan = s.testNan;
    m.testInf = s.testInf;
    if (s.pixels == 0) return m; // nothing in the mask: every metric stays undefined
    // No metric over NaN or inf is a number to trust (a max would drop a NaN, FLIP reads it as 0):
    // such a metric is NaN, which fails any threshold, and the counts say why. The per-pixel
    // metrics see the mask's pixels; SSIM's and FLIP's filters see every pixel of the image.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool maskedBad = s.maskedNonFinite > 0, imageBad = m.nonFinite() > 0;
    double values = 3.0 * double(s.pixels);
    double mse = s.sq / values;
    m.identical = mse == 0 && !maskedBad;
    if (wants(options, Metric::Mae)) m.mae = s.abs / values;
    if (wants(options, Metric::Rmse)) m.rmse = std::sqrt(mse);
    if (wants(options, Metric::Psnr))
        m.psnr = mse == 0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(1.0 / mse);
    if (wants(options, Metric::MaxAbs)) m.maxAbs = s.max;
    if (maskedBad)
        for (std::optional<double>* v : {&m.mae, &m.rmse, &m.psnr, &m.maxAbs})
            if (*v) *v = nan;
    if (imageBad) {
        if (wants(options, Metric::Ssim)) m.ssim = nan;
        if (wants(options, Metric::Flip)) m.flip = nan;
        return m;
    }
    if (wants(options, Metric::Ssim) && ref.width >= 11 && ref.height >= 11) {
        // Inputs are finite here (NaN and inf returned above) and the sums are double, so a NaN
        // from ssimChannel means no masked pixel inside the 5-pixel border: not computed.
        double sum = 0;
        bool ok = true;
        for (int c = 0; c < 3 && ok; ++c) {
            double v = ssimChannel(ref.plane(c), test.plane(c), ref.width, ref.height, mask);
            if (std::isnan(v)) ok = false;
            sum += v;
        }
        if (ok) m.ssim = sum / 3.0;
    }
    if (wants(options, Metric::Flip)) {
        std::vector<float> map = flipMap(ref, test, options.flipPixelsPerDegree, options.refIsSrgb, options.testIsSrgb);
        double sum = tbb::parallel_deterministic_reduce(
            tbb::blocked_range<size_t>(0, map.size(), 1 << 15), 0.0,
            [&](const tbb::blocked_range<size_t>& r, double acc) {
                for (size_t i = r.begin(); i < r.end(); ++i)
                    if (mask.kept(i)) acc += map[i];
                return acc;
            },
            [](double a, double b) { return a + b; });
        m.flip = sum / double(s.pixels);
    }
    return m;
}

std::vector<float> errorMap(const RgbImage& ref, const RgbImage& test, Metric metric,
                            const MetricOptions& options) {
    size_t n = ref.pixelCount();
    std::vector<float> out(n, 0.0f);
    switch (metric) {
    case Metric::Ssim: {
        out = ssimMap(ref, test);
        for (float& v : out) v = std::max(0.0f, 1.0f - v);
        return out;
    }
    case Metric::Flip:
        return flipMap(ref, test, options.flipPixelsPerDegree, options.refIsSrgb, options.testIsSrgb);
    default: break;
    }
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            float dr = std::fabs(test.r[i] - ref.r[i]), dg = std::fabs(test.g[i] - ref.g[i]),
                  db = std::fabs(test.b[i] - ref.b[i]);
            switch (metric) {
            case Metric::Mae: out[i] = (dr + dg + db) / 3.0f; break;
            case Metric::MaxAbs: out[i] = std::max({dr, dg, db}); break;
            default: out[i] = (dr * dr + dg * dg + db * db) / 3.0f; break; // rmse, psnr: squared error
            }
        }
    });
    return out;
}

} // namespace cmp
