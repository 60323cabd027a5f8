// The comparator's metrics from compare_baseline (flip.cpp, ssim.cpp and metrics.cpp built for the
// x86-64 baseline alone, in namespace cmp_baseline), behind types that name neither namespace, for
// tests/cmp_vector_paths_test.cpp. Implemented by cmp_vector_paths_bridge.cpp.
#pragma once

#include <vector>

namespace vector_paths {

struct Planes {
    int width = 0, height = 0;
    std::vector<float> r, g, b;
};

// Planes as either namespace's RgbImage.
template <class RgbImage>
RgbImage toRgb(const Planes& p) {
    RgbImage im;
    im.width = p.width;
    im.height = p.height;
    im.r = p.r;
    im.g = p.g;
    im.b = p.b;
    return im;
}

std::vector<float> baselineFlipMap(const Planes& ref, const Planes& test, bool srgb);
std::vector<float> baselineSsimMap(const std::vector<float>& ref, const std::vector<float>& test, int width,
                                   int height);
// mae, rmse, psnr, max_abs, ssim, flip, in that order.
std::vector<double> baselineMetrics(const Planes& ref, const Planes& test);

} // namespace vector_paths
