// LDR-FLIP (Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom, Fairchild, "FLIP: A Difference
// Evaluator for Alternating Images", HPG 2020), as the v1.x reference tool computes it, step by step.
// Inputs here are linear RGB in [0, 1] (the caller decodes 8-bit sRGB and clamps float images).
// Every 2-D filter of the method is a sum of separable Gaussian products, so each is applied as a
// horizontal then a vertical 1-D pass, rows in parallel (TBB). Borders replicate the edge pixel, as
// the reference implementation does.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include "cmp/metrics.h"
#include "core/error.h"

namespace cmp {
namespace {

using Plane = std::vector<float>;

// --- Colour spaces (sRGB primaries, D65) ---
// Linear RGB -> XYZ with the exact rational sRGB matrix; its inverse is computed in double.
struct ColorMatrices {
    double xyzFromRgb[3][3];
    double rgbFromXyz[3][3];
    double white[3]; // XYZ of linear RGB (1, 1, 1): the reference illuminant
};

const ColorMatrices& colorMatrices() {
    static const ColorMatrices m = [] {
        ColorMatrices c{};
        const double a[3][3] = {{10135552.0 / 24577794.0, 8788810.0 / 24577794.0, 4435075.0 / 24577794.0},
                                {2613072.0 / 12288897.0, 8788810.0 / 12288897.0, 887015.0 / 12288897.0},
                                {1425312.0 / 73733382.0, 8788810.0 / 73733382.0, 70074185.0 / 73733382.0}};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) c.xyzFromRgb[i][j] = a[i][j];
        double det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
                     a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
                     a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                // cofactor of (j, i) over det: the adjugate gives the inverse
                int r0 = (j + 1) % 3, r1 = (j + 2) % 3, c0 = (i + 1) % 3, c1 = (i + 2) % 3;
                c.rgbFromXyz[i][j] = (a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]) / det;
            }
        for (int i = 0; i < 3; ++i) c.white[i] = a[i][0] + a[i][1] + a[i][2];
        return c;
    }();
    return m;
}

inline void rgbToXyz(float r, float g, float b, float xyz[3]) {
    const auto& m = colorMatrices().xyzFromRgb;
    for (int i = 0; i < 3; ++i) xyz[i] = float(m[i][0] * r + m[i][1] * g + m[i][2] * b);
}

inline void xyzToRgb(const float xyz[3], float rgb[3]) {
    const auto& m = colorMatrices().rgbFromXyz;
    for (int i = 0; i < 3; ++i) rgb[i] = float(m[i][0] * xyz[0] + m[i][1] * xyz[1] + m[i][2] * xyz[2]);
}

// CIE L*a*b* of a linear RGB colour, relative to the D65 white of the sRGB primaries.
inline void rgbToLab(float r, float g, float b, float lab[3]) {
    const auto& c = colorMatrices();
    float xyz[3];
    rgbToXyz(r, g, b, xyz);
    constexpr float kDelta = 6.0f / 29.0f;
    constexpr float kDeltaCube = kDelta * kDelta * kDelta;
    constexpr float kFactor = 1.0f / (3.0f * kDelta * kDelta);
    float f[3];
    for (int i = 0; i < 3; ++i) {
        float t = xyz[i] / float(c.white[i]);
        f[i] = t > kDeltaCube ? std::cbrt(t) : kFactor * t + 4.0f / 29.0f;
    }
    lab[0] = 116.0f * f[1] - 16.0f;
    lab[1] = 500.0f * (f[0] - f[1]);
    lab[2] = 200.0f * (f[1] - f[2]);
}

// Hunt adjustment: chroma scaled by 0.01 L*, so dark colours differ less in hue (Hunt effect).
inline void huntAdjust(float lab[3]) {
    lab[1] *= 0.01f * lab[0];
    lab[2] *= 0.01f * lab[0];
}

// HyAB distance (Abasi et al. 2020): city-block in lightness, Euclidean in chroma.
inline float hyab(const float a[3], const float b[3]) {
    float dl = a[0] - b[0], da = a[1] - b[1], db = a[2] - b[2];
    return std::fabs(dl) + std::sqrt(da * da + db * db);
}

// --- Separable filtering with replicated borders ---
using Kernel = std::vector<float>; // odd length, centre at size / 2

void filterRows(const Plane& in, Plane& out, int width, int height, const Kernel& k) {
    int r = int(k.size()) / 2;
    out.resize(in.size());
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> padded(size_t(width + 2 * r));
        for (int y = rows.begin(); y < rows.end(); ++y) {
            const float* src = &in[size_t(y) * width];
            for (int i = 0; i < width + 2 * r; ++i) padded[size_t(i)] = src[std::clamp(i - r, 0, width - 1)];
            float* dst = &out[size_t(y) * width];
            std::fill(dst, dst + width, 0.0f);
            for (size_t j = 0; j < k.size(); ++j) {
                float w = k[j];
                const float* s = &padded[j];
                for (int x = 0; x < width; ++x) dst[x] += w * s[x];
            }
        }
    });
}

void filterColumns(const Plane& in, Plane& out, int width, int height, const Kernel& k) {
    int r = int(k.size()) / 2;
    out.resize(in.size());
    tbb::parallel_for(tbb::blocked_range<int>(0, height, 8), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
            float* dst = &out[size_t(y) * width];
            std::fill(dst, dst + width, 0.0f);
            for (size_t j = 0; j < k.size(); ++j) {
                int sy = std::clamp(y + int(j) - r, 0, height - 1);
                const float* s = &in[size_t(sy) * width];
                float w = k[j];
                for (int x = 0; x < width; ++x) dst[x] += w * s[x];
            }
        }
    });
}

// --- Step 2 filters: the contrast sensitivity functions (CSF) ---
// Each channel's CSF is a sum of two Gaussians in the spatial domain (paper eq. 2),
// s(x) = a1 sqrt(pi / b1) exp(-pi^2 x^2 / b1) + a2 sqrt(pi / b2) exp(-pi^2 x^2 / b2), with x in
// degrees, sampled on a (2r+1)^2 grid whose radius r = ceil(3 sqrt(max b / (2 pi^2)) ppd) covers the
// widest Gaussian, normalized to sum 1. Each term factors into a row and a column filter.
struct CsfParams {
    double a1, b1, a2, b2;
};
constexpr CsfParams kCsfA{1.0, 0.0047, 0.0, 1e-5};    // achromatic
constexpr CsfParams kCsfRG{1.0, 0.0053, 0.0, 1e-5};   // red-green
constexpr CsfParams kCsfBY{34.1, 0.04, 13.5, 0.025};  // blue-yellow

int csfRadius(double ppd) {
    double maxB = std::max({kCsfA.b1, kCsfA.b2, kCsfRG.b1, kCsfRG.b2, kCsfBY.b1, kCsfBY.b2});
    return int(std::ceil(3.0 * std::sqrt(maxB / (2.0 * M_PI * M_PI)) * ppd));
}

// The separable terms of one CSF: weight_t * (k_t (x) k_t), k_t normalized to sum 1, sum weight_t = 1.
struct SeparableSum {
    std::vector<Kernel> kernels;
    std::vector<float> weights;
};

SeparableSum csfFilter(const CsfParams& p, double ppd) {
    int r = csfRadius(ppd);
    double dx = 1.0 / ppd;
    SeparableSum out;
    std::vector<double> termSums;
    for (int t = 0; t < 2; ++t) {
        double a = t == 0 ? p.a1 : p.a2, b = t == 0 ? p.b1 : p.b2;
        if (a == 0) continue;
        std::vector<double> g(size_t(2 * r + 1));
        double sum = 0;
        for (int i = -r; i <= r; ++i) {
            double x = i * dx;
            g[size_t(i + r)] = std::exp(-M_PI * M_PI * x * x / b);
            sum += g[size_t(i + r)];
        }
        Kernel k(g.size());
        for (size_t i = 0; i < g.size(); ++i) k[i] = float(g[i] / sum);
        out.kernels.push_back(k);
        // The 2-D term sums to a sqrt(pi / b) (sum g)^2 before the joint normalization.
        termSums.push_back(a * std::sqrt(M_PI / b) * sum * sum);
    }
    double total = 0;
    for (double s : termSums) total += s;
    for (double s : termSums) out.weights.push_back(float(s / total));
    return out;
}

Plane applySeparableSum(const Plane& in, int width, int height, const SeparableSum& f) {
    Plane out(in.size(), 0.0f), tmp, term;
    for (size_t t = 0; t < f.kernels.size(); ++t) {
        filterRows(in, tmp, width, height, f.kernels[t]);
        filterColumns(tmp, term, width, height, f.kernels[t]);
        float w = f.weights[t];
        for (size_t i = 0; i < out.size(); ++i) out[i] += w * term[i];
    }
    return out;
}

// --- Step 6 filters: edge and point detectors ---
// The first (edges) and second (points) derivative of a Gaussian whose standard deviation is half the
// peak-to-trough width w = 0.082 degrees of human edge detection: sd = 0.5 w ppd pixels, radius
// ceil(3 sd). The 2-D x-filter is h(x) g(y); its negative weights are scaled to sum -1 and its
// positive ones to +1. The sign depends on x alone, so the scaling stays separable:
// h'(x) = h(x) / sum_{h<0}|h| or h(x) / sum_{h>0} h, times g(y) / sum g.
struct FeatureKernels {
    Kernel gauss, edge, point;
};

FeatureKernels featureKernels(double ppd) {
    constexpr double kW = 0.082;
    double sd = 0.5 * kW * ppd;
    int r = int(std::ceil(3.0 * sd));
    std::vector<double> g, e, p;
    for (int i = -r; i <= r; ++i) {
        double x = i;
        double gi = std::exp(-(x * x) / (2.0 * sd * sd));
        g.push_back(gi);
        e.push_back(-x * gi);
        p.push_back((x * x / (sd * sd) - 1.0) * gi);
    }
    double gSum = 0;
    for (double v : g) gSum += v;
    auto normalizeSigned = [&](const std::vector<double>& h) {
        double pos = 0, neg = 0;
        for (double v : h) (v > 0 ? pos : neg) += std::fabs(v);
        Kernel k(h.size());
        // With g normalized to sum 1 along y, each sign's 2-D sum is that sign's sum in h.
        for (size_t i = 0; i < h.size(); ++i) k[i] = float(h[i] < 0 ? h[i] / neg : (h[i] > 0 ? h[i] / pos : 0.0));
        return k;
    };
    FeatureKernels f;
    f.gauss.resize(g.size());
    for (size_t i = 0; i < g.size(); ++i) f.gauss[i] = float(g[i] / gSum);
    f.edge = normalizeSigned(e);
    f.point = normalizeSigned(p);
    return f;
}

// Per-image intermediate results.
struct Prepared {
    Plane l, a, b;            // Hunt-adjusted L*a*b* of the CSF-filtered image
    Plane edge, point;        // |edge response|, |point response| of the normalized achromatic channel
};

Prepared prepare(const RgbImage& img, double ppd) {
    int w = img.width, h = img.height;
    size_t n = img.pixelCount();
    const auto& cm = colorMatrices();

    // Step 1: linear RGB -> XYZ -> YCxCz, the opponent space whose axes are linear in XYZ (so the
    // CSF filtering of step 2 is meaningful): Y = 116 Y/Yw - 16, Cx = 500 (X/Xw - Y/Yw),
    // Cz = 200 (Y/Yw - Z/Zw).
    Plane y(n), cx(n), cz(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            float xyz[3];
            rgbToXyz(img.r[i], img.g[i], img.b[i], xyz);
            float xn = xyz[0] / float(cm.white[0]), yn = xyz[1] / float(cm.white[1]), zn = xyz[2] / float(cm.white[2]);
            y[i] = 116.0f * yn - 16.0f;
            cx[i] = 500.0f * (xn - yn);
            cz[i] = 200.0f * (yn - zn);
        }
    });

    Prepared out;
    // Step 2 (colour pipeline): spatial filtering of each opponent channel by its CSF, which removes
    // what a viewer at `ppd` pixels per degree cannot see.
    Plane fy, fcx, fcz;
    tbb::parallel_invoke([&] { fy = applySeparableSum(y, w, h, csfFilter(kCsfA, ppd)); },
                         [&] { fcx = applySeparableSum(cx, w, h, csfFilter(kCsfRG, ppd)); },
                         [&] { fcz = applySeparableSum(cz, w, h, csfFilter(kCsfBY, ppd)); });

    // Step 3: back to linear RGB and clamp to the unit cube (the filtered colour may leave the gamut),
    // Step 4: to CIE L*a*b*, then the Hunt adjustment (a*, b* scaled by 0.01 L*).
    out.l.resize(n);
    out.a.resize(n);
    out.b.resize(n);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            float yy = (fy[i] + 16.0f) / 116.0f;
            float xyz[3] = {(yy + fcx[i] / 500.0f) * float(cm.white[0]), yy * float(cm.white[1]),
                            (yy - fcz[i] / 200.0f) * float(cm.white[2])};
            float rgb[3];
            xyzToRgb(xyz, rgb);
            for (float& c : rgb) c = std::clamp(c, 0.0f, 1.0f);
            float lab[3];
            rgbToLab(rgb[0], rgb[1], rgb[2], lab);
            huntAdjust(lab);
            out.l[i] = lab[0];
            out.a[i] = lab[1];
            out.b[i] = lab[2];
        }
    });

    // Step 6 (feature pipeline): edges and points of the achromatic channel of the unfiltered image,
    // normalized to [0, 1] as (Y + 16) / 116.
    Plane yn(n);
    for (size_t i = 0; i < n; ++i) yn[i] = (y[i] + 16.0f) / 116.0f;
    FeatureKernels fk = featureKernels(ppd);
    Plane hg, he, hp;
    filterRows(yn, hg, w, h, fk.gauss); // Gaussian along x (for the y-derivative filters)
    filterRows(yn, he, w, h, fk.edge);  // first derivative along x
    filterRows(yn, hp, w, h, fk.point); // second derivative along x
    Plane ex, ey, px, py;
    filterColumns(he, ex, w, h, fk.gauss); // d/dx: derivative along x, Gaussian along y
    filterColumns(hg, ey, w, h, fk.edge);  // d/dy: the transposed filter
    filterColumns(hp, px, w, h, fk.gauss);
    filterColumns(hg, py, w, h, fk.point);
    out.edge.resize(n);
    out.point.resize(n);
    for (size_t i = 0; i < n; ++i) {
        out.edge[i] = std::sqrt(ex[i] * ex[i] + ey[i] * ey[i]);
        out.point[i] = std::sqrt(px[i] * px[i] + py[i] * py[i]);
    }
    return out;
}

} // namespace

std::vector<float> flipMap(const RgbImage& refLinear, const RgbImage& testLinear, double pixelsPerDegree) {
    SD_CHECK(refLinear.width == testLinear.width && refLinear.height == testLinear.height);
    double ppd = pixelsPerDegree > 0 ? pixelsPerDegree : defaultPixelsPerDegree();
    constexpr float kQc = 0.7f;  // colour exponent
    constexpr float kQf = 0.5f;  // feature exponent
    constexpr float kPc = 0.4f;  // colour redistribution: errors below pc * cmax ...
    constexpr float kPt = 0.95f; // ... map to [0, pt], the rest to (pt, 1]

    Prepared ref, test;
    tbb::parallel_invoke([&] { ref = prepare(refLinear, ppd); }, [&] { test = prepare(testLinear, ppd); });

    // Step 5: the largest colour difference, between Hunt-adjusted green and blue, raised to qc.
    float green[3], blue[3];
    rgbToLab(0, 1, 0, green);
    rgbToLab(0, 0, 1, blue);
    huntAdjust(green);
    huntAdjust(blue);
    float cmax = std::pow(hyab(green, blue), kQc);
    float pccmax = kPc * cmax;

    size_t n = refLinear.pixelCount();
    std::vector<float> error(n);
    const float invSqrt2 = float(1.0 / std::sqrt(2.0));
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t i = range.begin(); i < range.end(); ++i) {
            // Step 5: HyAB colour difference, raised to qc and redistributed to [0, 1].
            float a[3] = {ref.l[i], ref.a[i], ref.b[i]};
            float b[3] = {test.l[i], test.a[i], test.b[i]};
            float dc = std::pow(hyab(a, b), kQc);
            float deltaC = dc < pccmax ? (kPt / pccmax) * dc : kPt + ((dc - pccmax) / (cmax - pccmax)) * (1.0f - kPt);
            // Step 7: feature difference, the larger of the edge and point differences, scaled by
            // 1/sqrt(2) to [0, 1] and raised to qf.
            float df = std::max(std::fabs(ref.edge[i] - test.edge[i]), std::fabs(test.point[i] - ref.point[i]));
            float deltaF = std::pow(invSqrt2 * df, kQf);
            // Step 8: features amplify colour errors: error = deltaC ^ (1 - deltaF).
            error[i] = std::pow(deltaC, 1.0f - deltaF);
        }
    });
    return error;
}

} // namespace cmp
