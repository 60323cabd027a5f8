// Highlight analysis: the reference's highlights (luminance >= threshold * max) as 8-connected
// components, and how much of each one's energy the test keeps.
#include "cmp/analysis.h"

#include <algorithm>
#include <cmath>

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
    if (out.refMax <= 0) return out; // no highlight at all: loss 0, nothing missed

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

} // namespace cmp
