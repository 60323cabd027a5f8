// LDR-FLIP (Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom, Fairchild, "FLIP: A Difference
// Evaluator for Alternating Images", HPG 2020), as the v1.x reference tool computes it, step by step.
// Inputs here are linear RGB in [0, 1] (the caller decodes 8-bit sRGB and clamps float images).
// Every 2-D filter of the method is a sum of separable Gaussian products, so each is applied as a
// horizontal then a vertical 1-D pass, rows in parallel (TBB). Borders replicate the edge pixel, as
// the reference implementation does.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "cmp/metrics.h"
#include "core/error.h"

namespace cmp {
namespace {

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

inline void rgbToXyz(const ColorMatrices& c, float r, float g, float b, float xyz[3]) {
    const auto& m = c.xyzFromRgb;
    for (int i = 0; i < 3; ++i) xyz[i] = float(m[i][0] * r + m[i][1] * g + m[i][2] * b);
}

inline void xyzToRgb(const ColorMatrices& c, const float xyz[3], float rgb[3]) {
    const auto& m = c.rgbFromXyz;
    for (int i = 0; i < 3; ++i) rgb[i] = float(m[i][0] * xyz[0] + m[i][1] * xyz[1] + m[i][2] * xyz[2]);
}

// The cube root of t > 0 rounded to float: a bit-level first guess (within 4%) refined by two
// Halley steps in double (error ~e^3 each: 4e-2 -> 6e-5 -> 2e-13), so the float result is the
// correctly rounded root, as std::cbrt's is to within an ulp. Unlike the libm call it has no
// branch, so the colour loops vectorize.
inline float cubeRoot(float t) {
    uint32_t bits = std::bit_cast<uint32_t>(t);
    double x = double(std::bit_cast<float>(bits / 3u + 709921077u)); // exponent / 3, mantissa blended
    double td = t;
    for (int i = 0; i < 2; ++i) {
        double x3 = x * x * x;
        x *= (x3 + 2.0 * td) / (2.0 * x3 + td);
    }
    return float(x);
}

// CIE L*a*b* of a linear RGB colour, relative to the D65 white of the sRGB primaries.
inline void rgbToLab(const ColorMatrices& c, float r, float g, float b, float lab[3]) {
    float xyz[3];
    rgbToXyz(c, r, g, b, xyz);
    constexpr float kDelta = 6.0f / 29.0f;
    constexpr float kDeltaCube = kDelta * kDelta * kDelta;
    constexpr float kFactor = 1.0f / (3.0f * kDelta * kDelta);
    float f[3];
    for (int i = 0; i < 3; ++i) {
        float t = xyz[i] / float(c.white[i]);
        // Both branches computed and one selected; the root of max(t, delta^3) stays finite.
        float root = cubeRoot(std::max(t, kDeltaCube));
        f[i] = t > kDeltaCube ? root : kFactor * t + 4.0f / 29.0f;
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
// Every 2-D filter is applied as a horizontal pass over whole rows (one plane per 1-D kernel) and
// a vertical pass that reads 2r+1 of those rows per output row. Both inner loops keep a block of
// 32 outputs in vector registers and add the taps in kernel order starting from 0: the same sums,
// in the same order, as a plain tap-by-tap accumulation, so the result does not depend on the
// vector width. The loops are built twice, for AVX2 and for the baseline (SSE2), and the loader
// picks one for the CPU; AVX2 alone, not AVX-512 or FMA, whose fused multiply-adds would round
// differently.
using Kernel = std::vector<float>; // odd length, centre at size / 2
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define SD_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SD_VECTOR_CLONES
#endif
using F8 = float __attribute__((vector_size(32))); // GCC generic vector: two SSE or one AVX register
constexpr int kBlock = 32;                          // outputs per register block: four F8

// dst[x] = sum_j k[j] src[x + j] for x in [0, width); src holds width + taps - 1 values.
SD_VECTOR_CLONES void convolveRow(const float* src, const float* k, int taps, float* dst, int width) {
    int x = 0;
    for (; x + kBlock <= width; x += kBlock) {
        F8 acc[4] = {};
        for (int j = 0; j < taps; ++j) {
            const float w = k[j];
            for (int v = 0; v < 4; ++v) {
                F8 s;
                std::memcpy(&s, src + x + j + 8 * v, sizeof s);
                acc[v] += w * s;
            }
        }
        std::memcpy(dst + x, acc, sizeof acc);
    }
    for (; x < width; ++x) {
        float acc = 0;
        for (int j = 0; j < taps; ++j) acc += k[j] * src[x + j];
        dst[x] = acc;
    }
}

// dst[x] = sum_j k[j] rows[j][x] for x in [0, width).
SD_VECTOR_CLONES void combineRows(const float* const* rows, const float* k, int taps, float* dst, int width) {
    int x = 0;
    for (; x + kBlock <= width; x += kBlock) {
        F8 acc[4] = {};
        for (int j = 0; j < taps; ++j) {
            const float w = k[j];
            for (int v = 0; v < 4; ++v) {
                F8 s;
                std::memcpy(&s, rows[j] + x + 8 * v, sizeof s);
                acc[v] += w * s;
            }
        }
        std::memcpy(dst + x, acc, sizeof acc);
    }
    for (; x < width; ++x) {
        float acc = 0;
        for (int j = 0; j < taps; ++j) acc += k[j] * rows[j][x];
        dst[x] = acc;
    }
}

// Copies row `src` into `padded` with r replicated values on each side.
void padRow(const float* src, int width, int r, float* padded) {
    for (int i = 0; i < r; ++i) padded[i] = src[0];
    std::copy(src, src + width, padded + r);
    for (int i = 0; i < r; ++i) padded[r + width + i] = src[width - 1];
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


// Step 3: the CSF-filtered YCxCz back to linear RGB, clamped to the unit cube (the filtered colour
// may leave the gamut); step 4: to CIE L*a*b*, then the Hunt adjustment (a*, b* scaled by 0.01 L*).
// Blocks of eight pixels in generic vectors (the matrices in double, as the scalar path does, so
// both give the same bits), the rest through the scalar functions.
using D8 = double __attribute__((vector_size(64)));
using U8 = uint32_t __attribute__((vector_size(32)));

SD_VECTOR_CLONES void colourRow(const float* fy, const float* fcx, const float* fcz, int w, float* l, float* a,
                                float* b) {
    const ColorMatrices& cm = colorMatrices();
    const float wx = float(cm.white[0]), wy = float(cm.white[1]), wz = float(cm.white[2]);
    const auto& m = cm.rgbFromXyz;
    const auto& n = cm.xyzFromRgb;
    constexpr float kDelta = 6.0f / 29.0f;
    constexpr float kDeltaCube = kDelta * kDelta * kDelta;
    constexpr float kFactor = 1.0f / (3.0f * kDelta * kDelta);
    const F8 zero = {}, one = zero + 1.0f, deltaCube = zero + kDeltaCube;
    auto load = [](const float* p) {
        F8 v;
        std::memcpy(&v, p, sizeof v);
        return v;
    };
    auto toD = [](F8 v) { return __builtin_convertvector(v, D8); };
    auto toF = [](D8 v) { return __builtin_convertvector(v, F8); };
    auto unit = [&](F8 v) { return v < zero ? zero : (v > one ? one : v); };
    auto f = [&](F8 t) { // the L*a*b* f(t), cube root as cubeRoot() above
        F8 c = t > deltaCube ? t : deltaCube;
        U8 bits;
        std::memcpy(&bits, &c, sizeof bits);
        bits = bits / 3u + 709921077u;
        F8 guess;
        std::memcpy(&guess, &bits, sizeof guess);
        D8 x = toD(guess), td = toD(c);
        for (int i = 0; i < 2; ++i) {
            D8 x3 = x * x * x;
            x *= (x3 + 2.0 * td) / (2.0 * x3 + td);
        }
        return t > deltaCube ? toF(x) : kFactor * t + 4.0f / 29.0f;
    };
    int x = 0;
    for (; x + 8 <= w; x += 8) {
        F8 yy = (load(fy + x) + 16.0f) / 116.0f;
        D8 X = toD((yy + load(fcx + x) / 500.0f) * wx), Y = toD(yy * wy), Z = toD((yy - load(fcz + x) / 200.0f) * wz);
        D8 r = toD(unit(toF(m[0][0] * X + m[0][1] * Y + m[0][2] * Z)));
        D8 g = toD(unit(toF(m[1][0] * X + m[1][1] * Y + m[1][2] * Z)));
        D8 bb = toD(unit(toF(m[2][0] * X + m[2][1] * Y + m[2][2] * Z)));
        F8 f0 = f(toF(n[0][0] * r + n[0][1] * g + n[0][2] * bb) / wx);
        F8 f1 = f(toF(n[1][0] * r + n[1][1] * g + n[1][2] * bb) / wy);
        F8 f2 = f(toF(n[2][0] * r + n[2][1] * g + n[2][2] * bb) / wz);
        F8 lv = 116.0f * f1 - 16.0f;
        F8 av = (0.01f * lv) * (500.0f * (f0 - f1)), bv = (0.01f * lv) * (200.0f * (f1 - f2));
        std::memcpy(l + x, &lv, sizeof lv);
        std::memcpy(a + x, &av, sizeof av);
        std::memcpy(b + x, &bv, sizeof bv);
    }
    for (; x < w; ++x) {
        float yy = (fy[x] + 16.0f) / 116.0f;
        float xyz[3] = {(yy + fcx[x] / 500.0f) * wx, yy * wy, (yy - fcz[x] / 200.0f) * wz};
        float rgb[3];
        xyzToRgb(cm, xyz, rgb);
        for (float& c : rgb) c = std::clamp(c, 0.0f, 1.0f);
        float lab[3];
        rgbToLab(cm, rgb[0], rgb[1], rgb[2], lab);
        huntAdjust(lab);
        l[x] = lab[0];
        a[x] = lab[1];
        b[x] = lab[2];
    }
}

// Every kernel of the method for one viewing distance.
struct Filters {
    struct Term {
        int channel;   // 0 = Y, 1 = Cx, 2 = Cz
        Kernel kernel; // the 1-D factor, used along x and then along y
        float weight;  // the term's share of the channel's CSF
    };
    std::vector<Term> csf; // A, then RG, then BY terms
    int csfRadius = 0;
    FeatureKernels features;
    int featureRadius = 0;
};

Filters makeFilters(double ppd) {
    Filters f;
    const CsfParams* params[3] = {&kCsfA, &kCsfRG, &kCsfBY};
    for (int c = 0; c < 3; ++c) {
        SeparableSum s = csfFilter(*params[c], ppd);
        for (size_t t = 0; t < s.kernels.size(); ++t) f.csf.push_back({c, s.kernels[t], s.weights[t]});
    }
    f.csfRadius = csfRadius(ppd);
    f.features = featureKernels(ppd);
    f.featureRadius = int(f.features.gauss.size()) / 2;
    return f;
}

// Rows [first, first + rows) of one image after the horizontal passes: a band per CSF term, and
// the normalized achromatic channel filtered along x by the Gaussian, its first and its second
// derivative.
struct RowFiltered {
    std::vector<std::vector<float>> csf;
    std::vector<float> gauss, edge, point;
    int first = 0;
    void resize(size_t terms, size_t values) {
        csf.resize(terms);
        for (auto* v : {&gauss, &edge, &point}) v->resize(values);
        for (auto& v : csf) v.resize(values);
    }
};

// Steps 1 and 2 (horizontal half) and step 6 (horizontal half) for rows [y0, y1) of one image.
void filterImageRows(const RgbImage& img, const Filters& f, RowFiltered& out, int y0, int y1) {
    const int w = img.width, rc = f.csfRadius, rf = f.featureRadius;
    const ColorMatrices cm = colorMatrices();
    const float wx = float(cm.white[0]), wy = float(cm.white[1]), wz = float(cm.white[2]);
    std::vector<float> opp[3], padded[3];
    std::vector<float> yn(static_cast<size_t>(w)), ynPadded(static_cast<size_t>(w + 2 * rf));
    for (int c = 0; c < 3; ++c) {
        opp[c].resize(size_t(w));
        padded[c].resize(size_t(w + 2 * rc));
    }
    for (int y = y0; y < y1; ++y) {
        size_t src = size_t(y) * size_t(w), row = size_t(y - out.first) * size_t(w);
        const float *r = &img.r[src], *g = &img.g[src], *b = &img.b[src];
        // Step 1: linear RGB -> XYZ -> YCxCz, the opponent space whose axes are linear in XYZ (so
        // the CSF filtering of step 2 is meaningful): Y = 116 Y/Yw - 16, Cx = 500 (X/Xw - Y/Yw),
        // Cz = 200 (Y/Yw - Z/Zw).
        for (int x = 0; x < w; ++x) {
            float xyz[3];
            rgbToXyz(cm, r[x], g[x], b[x], xyz);
            float xn = xyz[0] / wx, ynorm = xyz[1] / wy, zn = xyz[2] / wz;
            opp[0][size_t(x)] = 116.0f * ynorm - 16.0f;
            opp[1][size_t(x)] = 500.0f * (xn - ynorm);
            opp[2][size_t(x)] = 200.0f * (ynorm - zn);
        }
        // Step 2, along x: each CSF term's 1-D factor on its opponent channel.
        for (int c = 0; c < 3; ++c) padRow(opp[c].data(), w, rc, padded[c].data());
        for (size_t t = 0; t < f.csf.size(); ++t) {
            const Kernel& k = f.csf[t].kernel;
            int kr = int(k.size()) / 2;
            convolveRow(padded[size_t(f.csf[t].channel)].data() + (rc - kr), k.data(), int(k.size()),
                        &out.csf[t][row], w);
        }
        // Step 6, along x: the achromatic channel of the unfiltered image normalized to [0, 1] as
        // (Y + 16) / 116, through the Gaussian (for the y-derivative filters) and the first and
        // second derivatives along x.
        for (int x = 0; x < w; ++x) yn[size_t(x)] = (opp[0][size_t(x)] + 16.0f) / 116.0f;
        padRow(yn.data(), w, rf, ynPadded.data());
        int taps = 2 * rf + 1;
        convolveRow(ynPadded.data(), f.features.gauss.data(), taps, &out.gauss[row], w);
        convolveRow(ynPadded.data(), f.features.edge.data(), taps, &out.edge[row], w);
        convolveRow(ynPadded.data(), f.features.point.data(), taps, &out.point[row], w);
    }
}

// Row y of one image after the vertical passes: Hunt-adjusted L*a*b* of the CSF-filtered image,
// and the edge and point magnitudes.
struct RowResult {
    std::vector<float> l, a, b, edge, point;
    std::vector<float> fy, fcx, fcz, tmp, t0, t1; // scratch
    std::vector<const float*> rows;
    explicit RowResult(int w) {
        for (auto* v : {&l, &a, &b, &edge, &point, &fy, &fcx, &fcz, &tmp, &t0, &t1}) v->resize(size_t(w));
    }
};

void filterImageColumns(const RowFiltered& in, const Filters& f, int w, int h, int y, RowResult& out) {
    auto gather = [&](const float* plane, int r) -> const float* const* {
        out.rows.resize(size_t(2 * r + 1));
        for (int j = 0; j <= 2 * r; ++j)
            out.rows[size_t(j)] = plane + size_t(std::clamp(y + j - r, 0, h - 1) - in.first) * size_t(w);
        return out.rows.data();
    };
    // Step 2, along y: each term's factor, weighted and summed per channel.
    std::vector<float>* channel[3] = {&out.fy, &out.fcx, &out.fcz};
    for (auto* c : channel) std::fill(c->begin(), c->end(), 0.0f);
    for (size_t t = 0; t < f.csf.size(); ++t) {
        const Kernel& k = f.csf[t].kernel;
        int kr = int(k.size()) / 2;
        combineRows(gather(in.csf[t].data(), kr), k.data(), int(k.size()), out.tmp.data(), w);
        float wt = f.csf[t].weight;
        float* dst = channel[f.csf[t].channel]->data();
        for (int x = 0; x < w; ++x) dst[x] += wt * out.tmp[size_t(x)];
    }
    // Steps 3 and 4 (colourRow).
    colourRow(out.fy.data(), out.fcx.data(), out.fcz.data(), w, out.l.data(), out.a.data(), out.b.data());
    // Step 6, along y: d/dx = derivative along x then Gaussian along y; d/dy = Gaussian along x then
    // the (transposed) derivative along y; the same for the second derivative.
    const FeatureKernels& fk = f.features;
    int rf = f.featureRadius, taps = 2 * rf + 1;
    combineRows(gather(in.edge.data(), rf), fk.gauss.data(), taps, out.t0.data(), w);   // ex
    combineRows(gather(in.gauss.data(), rf), fk.edge.data(), taps, out.t1.data(), w);   // ey
    for (int x = 0; x < w; ++x)
        out.edge[size_t(x)] = std::sqrt(out.t0[size_t(x)] * out.t0[size_t(x)] + out.t1[size_t(x)] * out.t1[size_t(x)]);
    combineRows(gather(in.point.data(), rf), fk.gauss.data(), taps, out.t0.data(), w);  // px
    combineRows(gather(in.gauss.data(), rf), fk.point.data(), taps, out.t1.data(), w);  // py
    for (int x = 0; x < w; ++x)
        out.point[size_t(x)] = std::sqrt(out.t0[size_t(x)] * out.t0[size_t(x)] + out.t1[size_t(x)] * out.t1[size_t(x)]);
}

} // namespace

std::vector<float> flipMap(const RgbImage& refLinear, const RgbImage& testLinear, double pixelsPerDegree) {
    SD_CHECK(refLinear.width == testLinear.width && refLinear.height == testLinear.height);
    double ppd = pixelsPerDegree > 0 ? pixelsPerDegree : defaultPixelsPerDegree();
    constexpr float kQc = 0.7f;  // colour exponent
    constexpr float kQf = 0.5f;  // feature exponent: pow(x, 0.5) is computed as sqrt(x)
    constexpr float kPc = 0.4f;  // colour redistribution: errors below pc * cmax ...
    constexpr float kPt = 0.95f; // ... map to [0, pt], the rest to (pt, 1]
    static_assert(kQf == 0.5f);

    const int w = refLinear.width, h = refLinear.height;
    const size_t n = refLinear.pixelCount();
    const Filters filters = makeFilters(ppd);

    // Step 5: the largest colour difference, between Hunt-adjusted green and blue, raised to qc.
    const ColorMatrices cm = colorMatrices();
    float green[3], blue[3];
    rgbToLab(cm, 0, 1, 0, green);
    rgbToLab(cm, 0, 0, 1, blue);
    huntAdjust(green);
    huntAdjust(blue);
    const float cmax = std::pow(hyab(green, blue), kQc);
    const float pccmax = kPc * cmax;
    const float invSqrt2 = float(1.0 / std::sqrt(2.0));

    // Bands of rows in parallel. Each band runs the horizontal passes of both images over its rows
    // and a halo of the filters' radius (into buffers its thread reuses, so the intermediate planes
    // never exist whole), then the vertical passes and the per-pixel error.
    const RgbImage* images[2] = {&refLinear, &testLinear};
    const int halo = std::max(filters.csfRadius, filters.featureRadius);
    constexpr int kBand = 40;
    std::vector<float> error(n);
    tbb::parallel_for(
        tbb::blocked_range<int>(0, (h + kBand - 1) / kBand, 1), [&](const tbb::blocked_range<int>& bands) {
            thread_local RowFiltered rowFiltered[2];
            RowResult ref(w), test(w);
            for (int band = bands.begin(); band < bands.end(); ++band) {
                const int y0 = band * kBand, y1 = std::min(h, y0 + kBand);
                const int first = std::max(0, y0 - halo), last = std::min(h, y1 + halo);
                for (int i = 0; i < 2; ++i) {
                    rowFiltered[i].resize(filters.csf.size(), size_t(last - first) * size_t(w));
                    rowFiltered[i].first = first;
                    filterImageRows(*images[i], filters, rowFiltered[i], first, last);
                }
                for (int y = y0; y < y1; ++y) {
                    filterImageColumns(rowFiltered[0], filters, w, h, y, ref);
                    filterImageColumns(rowFiltered[1], filters, w, h, y, test);
                    float* out = &error[size_t(y) * size_t(w)];
                    for (int x = 0; x < w; ++x) {
                        size_t i = size_t(x);
                        // Step 5: HyAB colour difference, raised to qc and redistributed to [0, 1].
                        float a[3] = {ref.l[i], ref.a[i], ref.b[i]};
                        float b[3] = {test.l[i], test.a[i], test.b[i]};
                        float dc = std::pow(hyab(a, b), kQc);
                        float deltaC = dc < pccmax ? (kPt / pccmax) * dc
                                                   : kPt + ((dc - pccmax) / (cmax - pccmax)) * (1.0f - kPt);
                        // Step 7: feature difference, the larger of the edge and point differences, scaled by
                        // 1/sqrt(2) to [0, 1] and raised to qf.
                        float df = std::max(std::fabs(ref.edge[i] - test.edge[i]),
                                            std::fabs(test.point[i] - ref.point[i]));
                        float deltaF = std::sqrt(invSqrt2 * df);
                        // Step 8: features amplify colour errors: error = deltaC ^ (1 - deltaF).
                        out[x] = std::pow(deltaC, 1.0f - deltaF);
                    }
                }
            }
        });
    return error;
}

} // namespace cmp
