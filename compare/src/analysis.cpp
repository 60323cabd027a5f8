// Image analyses beyond the metrics: the reference's highlights (luminance >= threshold * max) as
// 8-connected components with how much of each one's energy the test keeps, and the split of
// coverage mismatch into the silhouette band and interior pixels.
#include "cmp/analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"

namespace cmp {

std::vector<float> luminance(const RgbImage& image) {
    std::vector<float> out(image.pixelCount());
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = 0.2126f * image.r[i] + 0.7152f * image.g[i] + 0.0722f * image.b[i];
    return out;
}

int labelComponents(const std::vector<uint8_t>& on, int width, int height, std::vector<int>& labels) {
    SD_CHECK(on.size() == size_t(width) * size_t(height));
    labels.assign(on.size(), 0);
    int next = 0;
    std::vector<size_t> stack;
    for (size_t start = 0; start < on.size(); ++start) {
        if (!on[start] || labels[start]) continue;
        labels[start] = ++next;
        stack.push_back(start);
        // Flood fill with an explicit stack (no recursion depth limit on large highlights).
        while (!stack.empty()) {
            size_t i = stack.back();
            stack.pop_back();
            int x = int(i % size_t(width)), y = int(i / size_t(width));
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int nx = x + dx, ny = y + dy;
                    if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
                    size_t j = size_t(ny) * width + nx;
                    if (on[j] && !labels[j]) {
                        labels[j] = next;
                        stack.push_back(j);
                    }
                }
        }
    }
    return next;
}

LayerAnalysis analyzeLayer(const RgbImage& ref, const RgbImage& test, const Mask& mask,
                           const std::string& layerName, const AnalysisOptions& options) {
    SD_CHECK(ref.width == test.width && ref.height == test.height);
    const std::vector<uint32_t>& vertexCounts = options.vertexCounts;
    SD_CHECK(vertexCounts.empty() || vertexCounts.size() == ref.pixelCount());
    LayerAnalysis out;
    out.layer = layerName;
    out.threshold = options.threshold;
    out.width = ref.width;
    out.height = ref.height;
    std::vector<float> lr = luminance(ref), lt = luminance(test);
    size_t n = lr.size();
    out.lostEnergy.assign(n, 0.0f);
    for (size_t i = 0; i < n; ++i) {
        if (!mask.kept(i)) continue;
        if (std::isfinite(lr[i])) out.refMax = std::max(out.refMax, double(lr[i]));
        out.lostEnergy[i] = std::max(lr[i] - lt[i], 0.0f);
    }
    if (!mask.keep.empty() && std::none_of(mask.keep.begin(), mask.keep.end(), [](uint8_t k) { return k != 0; })) {
        out.loss = std::numeric_limits<double>::quiet_NaN(); // an empty mask: no loss is defined
        return out;
    }
    // No highlight at all, or only float noise (a maximum below options.floor, an absolute floor
    // the caller sets from the whole image): loss 0, nothing missed.
    if (out.refMax <= 0 || out.refMax < options.floor) {
        out.noHighlight = true;
        return out;
    }

    double cut = options.threshold * out.refMax;
    std::vector<uint8_t> on(n, 0);
    for (size_t i = 0; i < n; ++i)
        if (mask.kept(i) && double(lr[i]) >= cut) {
            on[i] = 1;
            ++out.highlightPixels;
            out.refEnergy += lr[i];
            out.testEnergy += lt[i];
        }
    out.loss = out.refEnergy > 0 ? 1.0 - out.testEnergy / out.refEnergy : 0.0;

    std::vector<int> labels;
    int count = labelComponents(on, ref.width, ref.height, labels);
    std::vector<Highlight> hs(static_cast<size_t>(count));
    if (!vertexCounts.empty())
        for (Highlight& h : hs) h.vertices = 0;
    std::vector<double> wx(static_cast<size_t>(count), 0.0), wy(static_cast<size_t>(count), 0.0);
    for (size_t i = 0; i < n; ++i) {
        if (!labels[i]) continue;
        size_t k = size_t(labels[i] - 1);
        Highlight& h = hs[k];
        double x = double(i % size_t(ref.width)) + 0.5, y = double(i / size_t(ref.width)) + 0.5;
        ++h.area;
        h.refPeak = std::max(h.refPeak, double(lr[i]));
        h.testPeak = std::max(h.testPeak, double(lt[i]));
        h.refEnergy += lr[i];
        h.testEnergy += lt[i];
        wx[k] += lr[i] * x;
        wy[k] += lr[i] * y;
        if (!vertexCounts.empty()) h.vertices += vertexCounts[i];
    }
    for (size_t k = 0; k < hs.size(); ++k) {
        Highlight& h = hs[k];
        if (h.area < options.minArea) continue;
        h.centroidX = h.refEnergy > 0 ? wx[k] / h.refEnergy : 0;
        h.centroidY = h.refEnergy > 0 ? wy[k] / h.refEnergy : 0;
        h.energyLost = h.refEnergy > 0 ? 1.0 - h.testEnergy / h.refEnergy : 0;
        h.missed = h.testPeak < 0.5 * h.refPeak;
        out.highlightsMissed += h.missed ? 1 : 0;
        out.highlights.push_back(h);
    }
    std::stable_sort(out.highlights.begin(), out.highlights.end(),
                     [](const Highlight& a, const Highlight& b) { return a.refEnergy > b.refEnergy; });
    return out;
}

bool surfacesApart(double a, double b) { return std::abs(a - b) > kSurfaceGap * std::max(std::abs(a), std::abs(b)); }

namespace {

std::optional<std::vector<float>> depths(const core::Image& image) {
    int c = image.channelIndex("depth.Z");
    if (c < 0) return std::nullopt;
    size_t n = size_t(image.width) * size_t(image.height), nc = image.channels.size();
    std::vector<float> d(n);
    for (size_t i = 0; i < n; ++i) d[i] = image.pixels[i * nc + size_t(c)];
    return d;
}

// Whether the surface seen at pixel (x, y) continues to (x + dx, y + dy): the inverse view depth,
// which is affine in screen space across a plane, extrapolated from the pixel behind (x - dx,
// y - dy) of the same object predicts the neighbour's within kSurfaceGap. Without that pixel: no.
bool continues(const std::vector<uint32_t>& ids, const std::vector<float>& depth, int width, int height, int x,
               int y, int dx, int dy) {
    int bx = x - dx, by = y - dy;
    if (bx < 0 || by < 0 || bx >= width || by >= height) return false;
    size_t i = size_t(y) * size_t(width) + size_t(x), j = size_t(y + dy) * size_t(width) + size_t(x + dx);
    size_t k = size_t(by) * size_t(width) + size_t(bx);
    if (ids[k] != ids[i]) return false;
    double di = depth[i], dj = depth[j], dk = depth[k];
    if (!(di > 0 && dj > 0 && dk > 0) || !std::isfinite(di + dj + dk)) return false;
    double predicted = 2 / di - 1 / dk;
    return std::abs(1 / dj - predicted) <= kSurfaceGap / di;
}

// 1 where the image has an edge among the eight neighbours inside the image: another id, or the
// same object at a depth more than kSurfaceGap apart that neither side's surface extrapolates to
// (a step; a plane seen at a grazing angle changes depth by more than that per pixel, smoothly).
std::vector<uint8_t> edges(const std::vector<uint32_t>& ids, const std::vector<float>* depth, int width, int height) {
    std::vector<uint8_t> e(ids.size(), 0);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            size_t i = size_t(y) * size_t(width) + size_t(x);
            bool edge = false;
            for (int dy = -1; dy <= 1 && !edge; ++dy)
                for (int dx = -1; dx <= 1 && !edge; ++dx) {
                    int nx = x + dx, ny = y + dy;
                    if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
                    size_t j = size_t(ny) * size_t(width) + size_t(nx);
                    edge = ids[j] != ids[i] ||
                           (depth && ids[i] != 0 && surfacesApart((*depth)[i], (*depth)[j]) &&
                            !continues(ids, *depth, width, height, x, y, dx, dy) &&
                            !continues(ids, *depth, width, height, nx, ny, -dx, -dy));
                }
            e[i] = edge ? 1 : 0;
        }
    return e;
}

bool edgeNear(const std::vector<uint8_t>& e, int x, int y, int width, int height) {
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
            if (e[size_t(ny) * size_t(width) + size_t(nx)]) return true;
        }
    return false;
}

} // namespace

CoverageSplit splitCoverage(const core::Image& ref, const core::Image& test) {
    SD_CHECK(ref.width == test.width && ref.height == test.height);
    CoverageSplit out;
    auto ia = objectIds(ref), ib = objectIds(test);
    if (!ia || !ib) return out;
    out.fromObjectIds = true;
    auto da = depths(ref), db = depths(test);
    out.fromDepth = da && db;
    const int w = ref.width, h = ref.height;
    const std::vector<float>* pa = out.fromDepth ? &*da : nullptr;
    const std::vector<float>* pb = out.fromDepth ? &*db : nullptr;
    std::vector<uint8_t> ea = edges(*ia, pa, w, h), eb = edges(*ib, pb, w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            size_t i = size_t(y) * size_t(w) + size_t(x);
            uint32_t a = (*ia)[i], b = (*ib)[i];
            bool otherObject = a != b;
            bool fartherSurface = !otherObject && a != 0 && out.fromDepth && surfacesApart((*pa)[i], (*pb)[i]);
            if (!otherObject && !fartherSurface) continue;
            if (edgeNear(ea, x, y, w, h) && edgeNear(eb, x, y, w, h)) {
                out.silhouette += otherObject ? 1 : 0; // a depth step at an outline is no mismatch
                continue;
            }
            ++out.interior;
            out.interiorDepth += fartherSurface ? 1 : 0;
            if (out.examples.size() < 8)
                out.examples.push_back({x, y, a, b, pa ? (*pa)[i] : 0.0f, pb ? (*pb)[i] : 0.0f});
        }
    return out;
}

} // namespace cmp
