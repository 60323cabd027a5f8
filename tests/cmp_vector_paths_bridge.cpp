// Compiled with cmp=cmp_baseline (tests/CMakeLists.txt): "cmp::" below is compare_baseline's.
#include "cmp_vector_paths.h"

#include "cmp/metrics.h"

namespace vector_paths {
namespace {

cmp::RgbImage rgb(const Planes& p) { return toRgb<cmp::RgbImage>(p); }

} // namespace

std::vector<float> baselineFlipMap(const Planes& ref, const Planes& test, bool srgb) {
    return cmp::flipMap(rgb(ref), rgb(test), 0, srgb, srgb);
}

std::vector<float> baselineSsimMap(const std::vector<float>& ref, const std::vector<float>& test, int width,
                                   int height) {
    std::vector<float> map;
    cmp::ssimChannel(ref, test, width, height, cmp::Mask{}, &map);
    return map;
}

std::vector<double> baselineMetrics(const Planes& ref, const Planes& test) {
    cmp::Metrics m = cmp::computeMetrics(rgb(ref), rgb(test), cmp::Mask{}, cmp::MetricOptions{});
    std::vector<double> out;
    for (cmp::Metric metric : cmp::allMetrics()) out.push_back(m.get(metric).value_or(-1.0));
    return out;
}

} // namespace vector_paths
