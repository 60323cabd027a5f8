// HDR-FLIP: the reference's exposure range, the tone mappers, and the largest LDR-FLIP error over the
// tone-mapped exposures (the paper's definition; constants as the paper and NVIDIA's tool state them).
#include "cmp/hdr_flip.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/enum_parse.h"
#include "core/error.h"

namespace cmp {

namespace {

constexpr core::EnumName<Tonemapper> kTonemapperNames[] = {
    {Tonemapper::Aces, "aces"}, {Tonemapper::Hable, "hable"}, {Tonemapper::Reinhard, "reinhard"}};

} // namespace

const char* toString(Tonemapper tonemapper) { return core::nameOf(kTonemapperNames, tonemapper); }

Tonemapper parseTonemapper(const std::string& name) {
    return core::valueOrFail(kTonemapperNames, name, "--tonemapper '" + name + "': unknown tone mapper");
}

namespace {

// Hable's filmic curve (Uncharted 2): shoulder A, linear B, angle C, toe D, E / F, white point W, with
// the exposure bias of 2 his published shader applies.
double hablePartial(double x) {
    const double A = 0.15, B = 0.50, C = 0.10, D = 0.20, E = 0.02, F = 0.30;
    return (x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F) - E / F;
}

float luminanceY(float r, float g, float b) { return 0.2126729f * r + 0.7151522f * g + 0.0721750f * b; }

} // namespace

double tonemap(Tonemapper tonemapper, double x) {
    switch (tonemapper) {
    case Tonemapper::Aces: { // Narkowicz's fit of the ACES film curve, with its 0.6 pre-scale
        double v = 0.6 * x;
        return (v * (2.51 * v + 0.03)) / (v * (2.43 * v + 0.59) + 0.14);
    }
    case Tonemapper::Hable: return hablePartial(2.0 * x) / hablePartial(11.2);
    case Tonemapper::Reinhard: return x / (1.0 + x);
    }
    return x;
}

ExposureRange exposureRange(const RgbImage& reference, Tonemapper tonemapper) {
    // The input the (increasing) tone curve maps to 0.85, by bisection.
    double lo = 0, hi = 1;
    while (tonemap(tonemapper, hi) < 0.85) hi *= 2;
    for (int i = 0; i < 100; ++i) {
        double mid = 0.5 * (lo + hi);
        (tonemap(tonemapper, mid) < 0.85 ? lo : hi) = mid;
    }
    const double xMax = 0.5 * (lo + hi);

    std::vector<float> y;
    y.reserve(reference.pixelCount());
    for (size_t i = 0; i < reference.pixelCount(); ++i) {
        float v = luminanceY(reference.r[i], reference.g[i], reference.b[i]);
        if (std::isfinite(v)) y.push_back(v);
    }
    ExposureRange range;
    if (y.empty()) return range;
    auto mid = y.begin() + std::ptrdiff_t(y.size() / 2);
    std::nth_element(y.begin(), mid, y.end());
    double median = *mid, maximum = *std::max_element(y.begin(), y.end());
    // An image with no light at all has no range: two exposures at 0 stops.
    if (!(maximum > 0)) return range;
    if (!(median > 0)) median = maximum;
    range.start = std::log2(xMax / maximum);
    range.stop = std::log2(xMax / median);
    range.count = std::max(2, int(std::ceil(range.stop - range.start)));
    return range;
}

HdrFlip hdrFlip(const RgbImage& ref, const RgbImage& test, Tonemapper tonemapper, double pixelsPerDegree) {
    HdrFlip out;
    out.tonemapper = tonemapper;
    out.range = exposureRange(ref, tonemapper);
    const size_t n = ref.pixelCount();
    out.map.assign(n, 0.0f);
    out.exposureMap.assign(n, 0.0f);
    const double step = (out.range.stop - out.range.start) / double(out.range.count - 1);
    RgbImage a, b; // each exposure's tone-mapped images, overwritten in full every time
    for (RgbImage* im : {&a, &b}) {
        im->width = ref.width;
        im->height = ref.height;
        for (int c = 0; c < 3; ++c) im->plane(c).resize(n);
    }
    const tbb::blocked_range<size_t> pixels(0, n, 1 << 14);
    for (int i = 0; i < out.range.count; ++i) {
        const float scale = float(std::exp2(out.range.start + double(i) * step));
        // Each pixel on its own (the same values whatever the split); the tone mapper is chosen
        // outside the loop so that each loop is one curve, which the compiler vectorizes.
        auto mapAll = [&](auto curve) {
            tbb::parallel_for(pixels, [&](const tbb::blocked_range<size_t>& r) {
                for (auto [src, dst] : {std::pair{&ref, &a}, std::pair{&test, &b}})
                    for (int c = 0; c < 3; ++c) {
                        const float* in = src->plane(c).data();
                        float* to = dst->plane(c).data();
                        for (size_t p = r.begin(); p < r.end(); ++p) {
                            const float v = curve(in[p] * scale);
                            to[p] = std::isnan(v) ? v : std::clamp(v, 0.0f, 1.0f);
                        }
                    }
            });
        };
        switch (tonemapper) {
        case Tonemapper::Aces: mapAll([](float x) { return float(tonemap(Tonemapper::Aces, x)); }); break;
        case Tonemapper::Hable: mapAll([](float x) { return float(tonemap(Tonemapper::Hable, x)); }); break;
        case Tonemapper::Reinhard:
            // Reinhard scales the colour by 1 / (1 + its luminance): the three channels together.
            tbb::parallel_for(pixels, [&](const tbb::blocked_range<size_t>& r) {
                for (auto [src, dst] : {std::pair{&ref, &a}, std::pair{&test, &b}})
                    for (size_t p = r.begin(); p < r.end(); ++p) {
                        const float rgb[3] = {src->r[p] * scale, src->g[p] * scale, src->b[p] * scale};
                        const float k = 1.0f / (1.0f + luminanceY(rgb[0], rgb[1], rgb[2]));
                        for (int c = 0; c < 3; ++c) {
                            const float v = rgb[c] * k;
                            dst->plane(c)[p] = std::isnan(v) ? v : std::clamp(v, 0.0f, 1.0f);
                        }
                    }
            });
            break;
        }
        std::vector<float> e = flipMap(a, b, pixelsPerDegree, false, false);
        const float level = float(i) / float(out.range.count - 1);
        tbb::parallel_for(pixels, [&](const tbb::blocked_range<size_t>& r) {
            for (size_t p = r.begin(); p < r.end(); ++p)
                if (e[p] > out.map[p]) {
                    out.map[p] = e[p];
                    out.exposureMap[p] = level;
                }
        });
    }
    return out;
}

} // namespace cmp
