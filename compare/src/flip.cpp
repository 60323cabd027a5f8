// LDR-FLIP (Andersson, Nilsson, Akenine-Moller, Oskarsson, Astrom, Fairchild, "FLIP: A Difference
// Evaluator for Alternating Images", HPG 2020), as the v1.x reference tool computes it, step by step.
// Each input is read as linear RGB in [0, 1]: an 8-bit sRGB file through the sRGB decode, a float
// file clamped (NaN as 0). Every 2-D filter of the method is a sum of separable Gaussian products,
// so each is applied as a horizontal then a vertical 1-D pass. Borders replicate the edge pixel, as
// the reference implementation does.
//
// How it runs: the image is cut into tiles (bands of rows by bands of columns), one TBB task each.
// A task streams its rows: each source row is decoded and filtered along x into a ring of the last
// 2R+1 rows (R the largest filter radius), and each output row is filtered along y from the ring,
// converted to L*a*b* and compared at once; so no intermediate plane ever exists whole and the
// ring stays in the core's cache. The result of a pixel does not depend on the tiling, the thread
// count or the vector width (see "Determinism" below).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cmp/metrics.h"
#include "core/error.h"
#include "core/vector_clones.h"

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

// The cube root of t > 0 rounded to float: a bit-level first guess (within 4%) refined by two
// Halley steps in double (error ~e^3 each: 4e-2 -> 6e-5 -> 2e-13), so the float result is the
// correctly rounded root, as std::cbrt's is to within an ulp. (colourRow, the per-pixel path,
// takes the same steps in float.)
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

// CIE L*a*b* of a linear RGB colour, relative to the D65 white of the sRGB primaries (used for the
// largest colour difference of step 5; colourRow is the per-pixel path).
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

// --- Determinism ---
// The inner loops work on blocks of 8 to 32 columns in GCC generic vectors (F8: one AVX or two SSE
// registers; D8: one AVX-512, two AVX or four SSE registers) and are built for AVX-512, AVX2 and
// the SSE2 baseline, the loader picking one for the CPU. Every column goes through the same
// operations in the same order (rows are padded to whole blocks, so there is no scalar tail), and
// the file is compiled without floating-point contraction (compare/CMakeLists.txt), so the bits
// are the same on every x86-64 CPU (tests/cmp_vector_paths_test.cpp holds the clone the CPU
// picks against this file built for the baseline alone).
// SD_VECTOR_CLONES (core/vector_clones.h) makes the clones; SHADEDIFF_NO_VECTOR_CLONES the baseline alone.
using F8 = float __attribute__((vector_size(32)));
using D8 = double __attribute__((vector_size(64)));
using U8 = uint32_t __attribute__((vector_size(32)));
using I8 = int32_t __attribute__((vector_size(32)));
using L8 = int64_t __attribute__((vector_size(64)));
constexpr int kBlock = 32; // rows are padded to whole blocks of 32 columns: four F8

[[gnu::always_inline]] inline F8 load8(const float* p) {
    F8 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
[[gnu::always_inline]] inline void store8(float* p, F8 v) { std::memcpy(p, &v, sizeof v); }
template <class To, class From> [[gnu::always_inline]] inline To bits(From v) {
    static_assert(sizeof(To) == sizeof(From));
    To t;
    std::memcpy(&t, &v, sizeof t);
    return t;
}
[[gnu::always_inline]] inline D8 toD(F8 v) { return __builtin_convertvector(v, D8); }
[[gnu::always_inline]] inline F8 toF(D8 v) { return __builtin_convertvector(v, F8); }
[[gnu::always_inline]] inline F8 abs8(F8 v) { return bits<F8>(bits<U8>(v) & 0x7fffffffu); }
[[gnu::always_inline]] inline F8 sqrt8(F8 v) { // lane by lane: the vectorizer makes it one sqrtps
    F8 r;
    for (int i = 0; i < 8; ++i) r[i] = std::sqrt(v[i]);
    return r;
}

// --- One-dimensional filters given by their halves ---
// The kernels of the method are even (Gaussians, the second derivative) or odd (the first
// derivative), so each is stored as its half h[d], d = 0 .. r, the tap at offset +d, and applied as
//   even: out[x] = sum_{d = r .. 1} h[d] (in[x - d] + in[x + d]) + h[0] in[x]
//   odd:  out[x] = sum_{d = r .. 1} h[d] (in[x + d] - in[x - d])
// (a correlation, as the reference tool's), the far taps first. `rows[r + d]` is the input at
// offset d: rows of the ring for the vertical pass, the same row shifted by d for the horizontal
// one. N kernels on the same input share its loads; bit i of OddMask says kernel i is odd.
struct Half {
    std::vector<float> h; // h[0] = centre
    int radius() const { return int(h.size()) - 1; }
};

template <int N, unsigned OddMask>
[[gnu::always_inline]] inline void correlate(const float* const* rows, int r, const float* const* halves,
                                             float* const* out, int n) {
    constexpr int V = N <= 2 ? 4 : 2; // F8 per block and kernel: as many accumulators as registers allow
    for (int x = 0; x < n; x += 8 * V) {
        F8 acc[N][V] = {};
        for (int d = r; d >= 1; --d) {
            const float* lo = rows[r - d] + x;
            const float* hi = rows[r + d] + x;
            for (int v = 0; v < V; ++v) {
                F8 a = load8(lo + 8 * v), b = load8(hi + 8 * v);
                F8 sum = a + b, diff = b - a;
                for (int i = 0; i < N; ++i) acc[i][v] += halves[i][d] * (((OddMask >> i) & 1u) ? diff : sum);
            }
        }
        for (int v = 0; v < V; ++v) {
            F8 centre = load8(rows[r] + x + 8 * v);
            for (int i = 0; i < N; ++i) {
                if (!((OddMask >> i) & 1u)) acc[i][v] += halves[i][0] * centre;
                store8(out[i] + x + 8 * v, acc[i][v]);
            }
        }
    }
}

SD_VECTOR_CLONES void correlateEven(const float* const* rows, int r, const float* h, float* out, int n) {
    correlate<1, 0u>(rows, r, &h, &out, n);
}
SD_VECTOR_CLONES void correlateEvenEven(const float* const* rows, int r, const float* const* h, float* const* out,
                                        int n) {
    correlate<2, 0u>(rows, r, h, out, n);
}
SD_VECTOR_CLONES void correlateOddEven(const float* const* rows, int r, const float* const* h, float* const* out,
                                       int n) {
    correlate<2, 1u>(rows, r, h, out, n);
}
SD_VECTOR_CLONES void correlateEvenOddEven(const float* const* rows, int r, const float* const* h,
                                           float* const* out, int n) {
    correlate<3, 2u>(rows, r, h, out, n);
}

// Element-wise row operations of the pipeline, eight values at a time. n: a multiple of 8.
SD_VECTOR_CLONES void weightedSumRow(float w0, const float* a, float w1, const float* b, float* out, int n) {
    for (int x = 0; x < n; x += 8) store8(out + x, w0 * load8(a + x) + w1 * load8(b + x));
}
SD_VECTOR_CLONES void magnitudeRow(const float* a, const float* b, float* out, int n) {
    for (int x = 0; x < n; x += 8) {
        F8 u = load8(a + x), v = load8(b + x);
        store8(out + x, sqrt8(u * u + v * v));
    }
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

// One separable term of a CSF: weight * (k (x) k), k normalized to sum 1; the weights sum to 1.
struct CsfTerm {
    int channel; // 0 = Y, 1 = Cx, 2 = Cz
    Half kernel;
    float weight;
};

void addCsfTerms(const CsfParams& p, int channel, double ppd, std::vector<CsfTerm>& terms) {
    int r = csfRadius(ppd);
    double dx = 1.0 / ppd;
    std::vector<double> termSums;
    size_t first = terms.size();
    for (int t = 0; t < 2; ++t) {
        double a = t == 0 ? p.a1 : p.a2, b = t == 0 ? p.b1 : p.b2;
        if (a == 0) continue;
        std::vector<double> g(size_t(r + 1));
        for (int d = 0; d <= r; ++d) {
            double x = d * dx;
            g[size_t(d)] = std::exp(-M_PI * M_PI * x * x / b);
        }
        double sum = 0; // over the whole kernel, -r .. r
        for (int i = -r; i <= r; ++i) sum += g[size_t(std::abs(i))];
        Half k;
        for (double v : g) k.h.push_back(float(v / sum));
        terms.push_back({channel, k, 0.0f});
        // The 2-D term sums to a sqrt(pi / b) (sum g)^2 before the joint normalization.
        termSums.push_back(a * std::sqrt(M_PI / b) * sum * sum);
    }
    double total = 0;
    for (double s : termSums) total += s;
    for (size_t t = 0; t < termSums.size(); ++t) terms[first + t].weight = float(termSums[t] / total);
}

// --- Step 6 filters: edge and point detectors ---
// The first (edges) and second (points) derivative of a Gaussian whose standard deviation is half the
// peak-to-trough width w = 0.082 degrees of human edge detection: sd = 0.5 w ppd pixels, radius
// ceil(3 sd). The 2-D x-filter is h(x) g(y); its negative weights are scaled to sum -1 and its
// positive ones to +1. The sign depends on x alone, so the scaling stays separable:
// h'(x) = h(x) / sum_{h<0}|h| or h(x) / sum_{h>0} h, times g(y) / sum g. (The first derivative is
// odd: both of its sign sums are the same sum, taken once over x > 0.)
struct FeatureKernels {
    Half gauss, edge, point;
};

FeatureKernels featureKernels(double ppd) {
    constexpr double kW = 0.082;
    double sd = 0.5 * kW * ppd;
    int r = int(std::ceil(3.0 * sd));
    std::vector<double> g, e, p; // offsets 0 .. r
    for (int d = 0; d <= r; ++d) {
        double x = d;
        double gd = std::exp(-(x * x) / (2.0 * sd * sd));
        g.push_back(gd);
        e.push_back(-x * gd);
        p.push_back((x * x / (sd * sd) - 1.0) * gd);
    }
    // Sums over the whole kernel, -r .. r.
    auto fullSums = [&](const std::vector<double>& h, double& pos, double& neg) {
        pos = neg = 0;
        for (int i = -r; i <= r; ++i) {
            double v = h[size_t(std::abs(i))];
            (v > 0 ? pos : neg) += std::fabs(v);
        }
    };
    double gSum, unused;
    fullSums(g, gSum, unused);
    FeatureKernels f;
    for (double v : g) f.gauss.h.push_back(float(v / gSum));
    double edgeSum = 0; // sum over x > 0 of |e|, the same for either sign
    for (int d = 1; d <= r; ++d) edgeSum += std::fabs(e[size_t(d)]);
    for (double v : e) f.edge.h.push_back(float(v / edgeSum));
    double pos, neg;
    fullSums(p, pos, neg);
    for (double v : p) f.point.h.push_back(float(v < 0 ? v / neg : (v > 0 ? v / pos : 0.0)));
    return f;
}

// Every kernel of the method for one viewing distance.
struct Filters {
    std::vector<CsfTerm> csf; // A, then RG, then BY terms
    int csfRadius = 0;
    FeatureKernels features;
    int featureRadius = 0;
    int radius = 0; // the largest
};

Filters makeFilters(double ppd) {
    Filters f;
    addCsfTerms(kCsfA, 0, ppd, f.csf);
    addCsfTerms(kCsfRG, 1, ppd, f.csf);
    addCsfTerms(kCsfBY, 2, ppd, f.csf);
    f.csfRadius = csfRadius(ppd);
    f.features = featureKernels(ppd);
    f.featureRadius = f.features.gauss.radius();
    f.radius = std::max(f.csfRadius, f.featureRadius);
    for (size_t t = 0; t < f.csf.size(); ++t) {
        SD_CHECK(f.csf[t].kernel.radius() == f.csfRadius);
        const bool alone = (t == 0 || f.csf[t - 1].channel != f.csf[t].channel) &&
                           (t + 1 == f.csf.size() || f.csf[t + 1].channel != f.csf[t].channel);
        SD_CHECK(!alone || f.csf[t].weight == 1.0f); // s / s for a channel of one term
    }
    SD_CHECK(f.features.edge.radius() == f.featureRadius && f.features.point.radius() == f.featureRadius);
    return f;
}

// --- Steps 1, 3 and 4 on rows of pixels ---

inline float clampUnit(float v) { return std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f); }

// dst[i] = the FLIP input of src[i] for i < n, eight at a time: an 8-bit code through the table,
// NaN as 0, clamped to [0, 1]. Returns whether some value is no code and still needs the formula.
SD_VECTOR_CLONES bool inputRow(const float* src, float* dst, int n, bool srgb, const SrgbCodes& t) {
    const F8 zero = {}, one = zero + 1.0f;
    I8 missed = {};
    auto block = [&](F8 value) {
        if (srgb) {
            F8 c = value * 255.0f;
            I8 inRange = (c >= zero) & (c <= zero + 255.0f); // false for NaN
            I8 code = __builtin_convertvector(inRange ? c + 0.5f : zero, I8);
            F8 k = __builtin_convertvector(code, F8); // the two stored forms, as srgbCodes() computes them
            F8 linear;
            for (int i = 0; i < 8; ++i) linear[i] = t.linear[size_t(code[i])];
            I8 hit = inRange & ((k / 255.0f == value) | (k * (1.0f / 255.0f) == value));
            missed |= ~hit;
            value = hit ? linear : value;
        }
        value = value == value ? value : zero;
        return value < zero ? zero : (value > one ? one : value);
    };
    int x = 0;
    for (; x + 8 <= n; x += 8) store8(dst + x, block(load8(src + x)));
    if (x < n) { // the last few through the same block, padded with zeros (code 0)
        float tail[8] = {};
        std::copy(src + x, src + n, tail);
        store8(tail, block(load8(tail)));
        std::copy(tail, tail + (n - x), dst + x);
    }
    int any = 0;
    for (int i = 0; i < 8; ++i) any |= missed[i];
    return any != 0;
}

// The FLIP input of one row span: an 8-bit sRGB value through the decode (srgbCodes()'s table for
// the 256 codes, as srgbToLinear(RgbImage&) does; any other value through the formula), then every
// value clamped to [0, 1], NaN as 0. Source column x0 + i for i in [0, n), replicated past the
// image's borders.
void flipInputSpan(const float* row, int width, int x0, int n, bool srgb, float* out) {
    const int left = std::clamp(-x0, 0, n), right = std::clamp(x0 + n - width, 0, n - left);
    const int count = n - left - right; // >= 1: every span overlaps the image
    const float* src = row + x0 + left;
    float* dst = out + left;
    const SrgbCodes& t = srgbCodes();
    if (inputRow(src, dst, count, srgb, t))
        for (int i = 0; i < count; ++i)
            if (t.codeOf(src[i]) < 0) dst[i] = clampUnit(srgbToLinear(src[i]));
    std::fill(out, dst, dst[0]);
    std::fill(dst + count, out + n, dst[count - 1]);
}

// Step 1: linear RGB -> XYZ -> YCxCz, the opponent space whose axes are linear in XYZ (so the CSF
// filtering of step 2 is meaningful): Y = 116 Y/Yw - 16, Cx = 500 (X/Xw - Y/Yw), Cz = 200 (Y/Yw -
// Z/Zw); and the achromatic channel normalized to [0, 1], yn = (Y + 16) / 116, that step 6's edge
// and point detectors see. In float, as the reference tool; n: a multiple of 8.
SD_VECTOR_CLONES void opponentRow(const float* r, const float* g, const float* b, int n, float* y, float* cx,
                                  float* cz, float* yn) {
    const ColorMatrices& cm = colorMatrices();
    float m[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m[i][j] = float(cm.xyzFromRgb[i][j]);
    const float wx = float(cm.white[0]), wy = float(cm.white[1]), wz = float(cm.white[2]);
    for (int x = 0; x < n; x += 8) {
        F8 R = load8(r + x), G = load8(g + x), B = load8(b + x);
        F8 xn = (m[0][0] * R + m[0][1] * G + m[0][2] * B) / wx;
        F8 ynorm = (m[1][0] * R + m[1][1] * G + m[1][2] * B) / wy;
        F8 zn = (m[2][0] * R + m[2][1] * G + m[2][2] * B) / wz;
        F8 yv = 116.0f * ynorm - 16.0f;
        store8(y + x, yv);
        store8(cx + x, 500.0f * (xn - ynorm));
        store8(cz + x, 200.0f * (ynorm - zn));
        store8(yn + x, (yv + 16.0f) / 116.0f);
    }
}

// Step 3: the CSF-filtered YCxCz back to linear RGB, clamped to the unit cube (the filtered colour
// may leave the gamut); step 4: to CIE L*a*b*, then the Hunt adjustment (a*, b* scaled by 0.01 L*).
// The operations of xyzToRgb, rgbToLab and huntAdjust in float, eight pixels at a time; the cube
// root is cubeRoot's bit-level guess refined by two Halley steps in float, within 3 ulp of
// std::cbrt (checked over every float of [(6/29)^3, 1.2]). n: a multiple of 8.
SD_VECTOR_CLONES void colourRow(const float* fy, const float* fcx, const float* fcz, int n, float* l, float* a,
                                float* b) {
    const ColorMatrices& cm = colorMatrices();
    const float wx = float(cm.white[0]), wy = float(cm.white[1]), wz = float(cm.white[2]);
    float m[3][3], k[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            m[i][j] = float(cm.rgbFromXyz[i][j]);
            k[i][j] = float(cm.xyzFromRgb[i][j]);
        }
    constexpr float kDelta = 6.0f / 29.0f;
    constexpr float kDeltaCube = kDelta * kDelta * kDelta;
    constexpr float kFactor = 1.0f / (3.0f * kDelta * kDelta);
    const F8 zero = {}, one = zero + 1.0f, deltaCube = zero + kDeltaCube;
    auto unit = [&](F8 v) { return v < zero ? zero : (v > one ? one : v); };
    auto f = [&](F8 t) { // the L*a*b* f(t)
        F8 c = t > deltaCube ? t : deltaCube;
        F8 x = bits<F8>(bits<U8>(c) / 3u + 709921077u);
        for (int i = 0; i < 2; ++i) {
            F8 x3 = x * x * x;
            x *= (x3 + 2.0f * c) / (2.0f * x3 + c);
        }
        return t > deltaCube ? x : kFactor * t + 4.0f / 29.0f;
    };
    for (int x = 0; x < n; x += 8) {
        F8 yy = (load8(fy + x) + 16.0f) / 116.0f;
        F8 X = (yy + load8(fcx + x) / 500.0f) * wx, Y = yy * wy, Z = (yy - load8(fcz + x) / 200.0f) * wz;
        F8 r = unit(m[0][0] * X + m[0][1] * Y + m[0][2] * Z);
        F8 g = unit(m[1][0] * X + m[1][1] * Y + m[1][2] * Z);
        F8 bb = unit(m[2][0] * X + m[2][1] * Y + m[2][2] * Z);
        F8 f0 = f((k[0][0] * r + k[0][1] * g + k[0][2] * bb) / wx);
        F8 f1 = f((k[1][0] * r + k[1][1] * g + k[1][2] * bb) / wy);
        F8 f2 = f((k[2][0] * r + k[2][1] * g + k[2][2] * bb) / wz);
        F8 lv = 116.0f * f1 - 16.0f;
        store8(l + x, lv);
        store8(a + x, (0.01f * lv) * (500.0f * (f0 - f1)));
        store8(b + x, (0.01f * lv) * (200.0f * (f1 - f2)));
    }
}

// --- Steps 5, 7 and 8: the per-pixel error ---

// Powers, eight at a time, in double: log2 x from the exponent and 2 atanh((m - 1) / (m + 1)) of
// the mantissa m in [sqrt(1/2), sqrt(2)) (series to s^13: error < 1e-12), and 2^t from round(t)
// in the exponent bits and e^(f ln 2) for the rest (Taylor to degree 10: error < 3e-13); so a
// power rounded to float is the correctly rounded one but for ties closer than 1e-12, i.e. what
// std::pow(float, float) gives to within one ulp.

// log2 x for float x > 0 (subnormals included).
[[gnu::always_inline]] inline D8 log2Positive(F8 x) {
    const F8 zero = {};
    const I8 small = x < zero + 0x1p-126f; // subnormal: scale into the normal range first
    F8 xs = small ? x * 0x1p24f : x;
    U8 u = bits<U8>(xs);
    I8 e = bits<I8>(u >> 23u) - 127 + (small & -24);
    F8 m = bits<F8>((u & 0x7fffffu) | 0x3f800000u); // [1, 2)
    const I8 big = m > zero + 1.41421356f;
    m = big ? m * 0.5f : m;
    e -= big; // big is -1 where true
    D8 md = toD(m), ed = toD(__builtin_convertvector(e, F8));
    D8 s = (md - 1.0) / (md + 1.0), s2 = s * s;
    D8 series = D8{} + 1.0 / 13;
    for (double c : {1.0 / 11, 1.0 / 9, 1.0 / 7, 1.0 / 5, 1.0 / 3, 1.0}) series = c + s2 * series;
    constexpr double kLog2e = 1.4426950408889634074;
    return ed + (2.0 * s * series) * kLog2e;
}

// 2^t rounded to float, for t <= 128 (below -1000 it is 0).
[[gnu::always_inline]] inline F8 exp2ToFloat(D8 t) {
    constexpr double kLn2 = 0.69314718055994530942;
    const D8 dzero = {};
    t = t < dzero - 1000.0 ? dzero - 1000.0 : t; // 2^-1000 is still a normal double; as float it is 0
    constexpr double kRound = 0x1.8p52;          // t + 1.5 2^52 rounds t to an integer n, kept in its low bits
    D8 kd = t + kRound;
    D8 g = (t - (kd - kRound)) * kLn2; // |g| <= ln(2) / 2
    D8 p = dzero + 1.0 / 3628800;
    for (double c : {1.0 / 362880, 1.0 / 40320, 1.0 / 5040, 1.0 / 720, 1.0 / 120, 1.0 / 24, 1.0 / 6, 0.5, 1.0, 1.0})
        p = c + g * p;
    D8 scale = bits<D8>((bits<L8>(kd) + 1023) << 52); // 2^n
    return toF(p * scale);
}

struct ErrorConstants {
    float qc, cmax, pccmax, pt, invSqrt2;
};

// One image's row after every filter: Hunt-adjusted L*a*b* of the CSF-filtered image, and the
// edge and point magnitudes.
struct FilteredRow {
    const float *l, *a, *b, *edge, *point;
    FilteredRow offset(int x) const { return {l + x, a + x, b + x, edge + x, point + x}; }
};

// Steps 5, 7 and 8 for n pixels (a multiple of 8). With h the HyAB distance, dc = h^qc and
// e = 1 - deltaF, the error deltaC^e is, below the redistribution's knee (dc < pc cmax, nearly
// every pixel), (pt / (pc cmax))^e dc^e = 2^(e (log2(pt / (pc cmax)) + qc log2 h)): one log and
// one exponential, and the knee test qc log2 h < log2(pc cmax) needs no power at all. Blocks with
// a pixel above the knee also take the literal path for those pixels.
SD_VECTOR_CLONES void errorRow(FilteredRow ref, FilteredRow test, ErrorConstants k, float* out, int n) {
    const F8 zero = {}, one = zero + 1.0f;
    const D8 qc = D8{} + double(k.qc), logKnee = D8{} + std::log2(double(k.pccmax)),
             logBelow = D8{} + std::log2(double(k.pt) / double(k.pccmax));
    const float above = 1.0f - k.pt, range = k.cmax - k.pccmax;
    for (int x = 0; x < n; x += 8) {
        // Step 5: HyAB colour difference h, raised to qc and redistributed to [0, 1].
        F8 dl = load8(ref.l + x) - load8(test.l + x);
        F8 da = load8(ref.a + x) - load8(test.a + x), db = load8(ref.b + x) - load8(test.b + x);
        F8 h = abs8(dl) + sqrt8(da * da + db * db);
        // Step 7: feature difference, the larger of the edge and point differences, scaled by
        // 1/sqrt(2) to [0, 1] and raised to qf = 0.5 (a square root).
        F8 de = abs8(load8(ref.edge + x) - load8(test.edge + x));
        F8 dp = abs8(load8(test.point + x) - load8(ref.point + x));
        F8 e = one - sqrt8(k.invSqrt2 * (de < dp ? dp : de));
        // Step 8: features amplify colour errors: error = deltaC ^ e (0^0 = 1, as std::pow).
        const I8 none = h == zero;
        D8 logH = log2Positive(none ? one : h), qcLogH = qc * logH;
        D8 ed = toD(e);
        F8 error = exp2ToFloat(ed * (logBelow + qcLogH));
        I8 aboveKnee = __builtin_convertvector(qcLogH >= logKnee, I8) & ~none;
        int anyAbove = 0;
        for (int i = 0; i < 8; ++i) anyAbove |= aboveKnee[i];
        if (anyAbove) {
            F8 dc = exp2ToFloat(qcLogH);
            F8 deltaC = k.pt + ((dc - k.pccmax) / range) * above; // in (pt, 1]
            F8 high = exp2ToFloat(ed * log2Positive(aboveKnee ? deltaC : one));
            error = aboveKnee ? high : error;
        }
        store8(out + x, none ? (e == zero ? one : zero) : error);
    }
}

// --- The streaming pipeline ---

// What one task keeps per image: a ring of the horizontally filtered rows (a plane per CSF term and
// the achromatic channel through the Gaussian, its first and its second derivative), the decoded
// input span of one row, and the vertical results of one output row.
struct ImageWork {
    std::vector<float> ring;
    std::vector<float> in[3], opp[3], yn;
    std::vector<float> fy, fcx, fcz, t0, t1, ex, ey, px, py, l, a, b, edge, point;
    std::vector<const float*> rows; // the 2r+1 inputs of one correlation
};

class Pipeline {
public:
    Pipeline(const Filters& f, int width, int height) : f_(f), w_(width), h_(height) {
        planes_ = int(f.csf.size()) + 3;
        slots_ = 2 * f.radius + 1;
    }

    // Rows [y0, y1), columns [x0, x1) of the error map.
    void run(const RgbImage* const images[2], const bool srgb[2], const ErrorConstants& k, int x0, int x1, int y0,
             int y1, float* error, ImageWork work[2]) const {
        const int stride = (x1 - x0 + kBlock - 1) / kBlock * kBlock;
        const int span = (stride + 2 * f_.radius + 7) / 8 * 8;
        for (int i = 0; i < 2; ++i) prepare(work[i], stride, span);
        std::vector<float>& out = work[0].t0; // reused after the vertical passes
        int last = std::max(0, y0 - f_.radius) - 1;
        for (int y = y0; y < y1; ++y) {
            for (int need = std::min(h_ - 1, y + f_.radius); last < need;) {
                ++last;
                for (int i = 0; i < 2; ++i) horizontal(*images[i], srgb[i], work[i], x0, last, stride, span);
            }
            for (int i = 0; i < 2; ++i) vertical(work[i], y, stride);
            auto row = [](const ImageWork& wk) {
                return FilteredRow{wk.l.data(), wk.a.data(), wk.b.data(), wk.edge.data(), wk.point.data()};
            };
            // Whole blocks of eight straight into the map, the last partial one through `out`.
            float* dst = error + size_t(y) * size_t(w_) + size_t(x0);
            const int valid = x1 - x0, whole = valid / 8 * 8;
            FilteredRow ref = row(work[0]), test = row(work[1]);
            errorRow(ref, test, k, dst, whole);
            if (whole < valid) {
                errorRow(ref.offset(whole), test.offset(whole), k, out.data(), 8);
                std::copy(out.begin(), out.begin() + (valid - whole), dst + whole);
            }
        }
    }

private:
    float* ringRow(ImageWork& wk, int sourceRow, int plane, int stride) const {
        return wk.ring.data() + (size_t(sourceRow % slots_) * size_t(planes_) + size_t(plane)) * size_t(stride);
    }

    void prepare(ImageWork& wk, int stride, int span) const {
        wk.ring.resize(size_t(slots_) * size_t(planes_) * size_t(stride));
        for (auto* v : {&wk.in[0], &wk.in[1], &wk.in[2], &wk.opp[0], &wk.opp[1], &wk.opp[2], &wk.yn})
            v->assign(size_t(span), 0.0f);
        for (auto* v : {&wk.fy, &wk.fcx, &wk.fcz, &wk.t0, &wk.t1, &wk.ex, &wk.ey, &wk.px, &wk.py, &wk.l, &wk.a,
                        &wk.b, &wk.edge, &wk.point})
            v->resize(size_t(stride));
    }

    // Source row sy: steps 1, 2 (along x) and 6 (along x) into the ring. Output column x of the tile
    // is input element R + x of the span, which starts R columns left of the tile (replicated at the
    // image's borders).
    void horizontal(const RgbImage& img, bool srgb, ImageWork& wk, int x0, int sy, int stride, int span) const {
        const int R = f_.radius;
        const size_t rowStart = size_t(sy) * size_t(w_);
        for (int c = 0; c < 3; ++c)
            flipInputSpan(img.plane(c).data() + rowStart, w_, x0 - R, span, srgb, wk.in[c].data());
        opponentRow(wk.in[0].data(), wk.in[1].data(), wk.in[2].data(), span, wk.opp[0].data(), wk.opp[1].data(),
                    wk.opp[2].data(), wk.yn.data());
        // Step 2, along x: each CSF term's 1-D factor on its opponent channel (terms of one channel
        // share the loads).
        std::vector<const float*>& rows = wk.rows;
        auto shifted = [&](const float* centre, int r) {
            rows.resize(size_t(2 * r + 1));
            for (int j = 0; j <= 2 * r; ++j) rows[size_t(j)] = centre + (j - r);
            return rows.data();
        };
        const int rc = f_.csfRadius, rf = f_.featureRadius;
        for (size_t t = 0; t < f_.csf.size();) {
            const int c = f_.csf[t].channel;
            const float* const* in = shifted(wk.opp[c].data() + R, rc);
            if (t + 1 < f_.csf.size() && f_.csf[t + 1].channel == c) {
                const float* h[2] = {f_.csf[t].kernel.h.data(), f_.csf[t + 1].kernel.h.data()};
                float* out[2] = {ringRow(wk, sy, int(t), stride), ringRow(wk, sy, int(t) + 1, stride)};
                correlateEvenEven(in, rc, h, out, stride);
                t += 2;
            } else {
                correlateEven(in, rc, f_.csf[t].kernel.h.data(), ringRow(wk, sy, int(t), stride), stride);
                t += 1;
            }
        }
        // Step 6, along x: the normalized achromatic channel through the Gaussian (for the
        // y-derivative filters) and the first and second derivatives along x.
        const FeatureKernels& fk = f_.features;
        const int p = int(f_.csf.size());
        const float* h[3] = {fk.gauss.h.data(), fk.edge.h.data(), fk.point.h.data()};
        float* out[3] = {ringRow(wk, sy, p, stride), ringRow(wk, sy, p + 1, stride), ringRow(wk, sy, p + 2, stride)};
        correlateEvenOddEven(shifted(wk.yn.data() + R, rf), rf, h, out, stride);
    }

    // Output row y: steps 2 (along y), 3, 4 and 6 (along y) from the ring.
    void vertical(ImageWork& wk, int y, int stride) const {
        std::vector<const float*>& rows = wk.rows;
        auto around = [&](int plane, int r) {
            rows.resize(size_t(2 * r + 1));
            for (int j = 0; j <= 2 * r; ++j)
                rows[size_t(j)] = ringRow(wk, std::clamp(y + j - r, 0, h_ - 1), plane, stride);
            return rows.data();
        };
        // Step 2, along y: each term's factor, weighted and summed per channel.
        std::vector<float>* channel[3] = {&wk.fy, &wk.fcx, &wk.fcz};
        const int rc = f_.csfRadius, rf = f_.featureRadius;
        for (size_t t = 0; t < f_.csf.size();) {
            const CsfTerm& term = f_.csf[t];
            float* dst = channel[term.channel]->data();
            if (t + 1 == f_.csf.size() || f_.csf[t + 1].channel != term.channel) {
                // A channel's only term has weight 1 (makeFilters checks it): straight into the channel.
                correlateEven(around(int(t), rc), rc, term.kernel.h.data(), dst, stride);
                t += 1;
                continue;
            }
            const CsfTerm& second = f_.csf[t + 1];
            correlateEven(around(int(t), rc), rc, term.kernel.h.data(), wk.t0.data(), stride);
            correlateEven(around(int(t) + 1, rc), rc, second.kernel.h.data(), wk.t1.data(), stride);
            weightedSumRow(term.weight, wk.t0.data(), second.weight, wk.t1.data(), dst, stride);
            t += 2;
        }
        // Steps 3 and 4.
        colourRow(wk.fy.data(), wk.fcx.data(), wk.fcz.data(), stride, wk.l.data(), wk.a.data(), wk.b.data());
        // Step 6, along y: d/dx = derivative along x then Gaussian along y; d/dy = Gaussian along x
        // then the derivative along y; the same for the second derivative.
        const FeatureKernels& fk = f_.features;
        const int p = int(f_.csf.size());
        correlateEven(around(p + 1, rf), rf, fk.gauss.h.data(), wk.ex.data(), stride);
        const float* h[2] = {fk.edge.h.data(), fk.point.h.data()};
        float* out[2] = {wk.ey.data(), wk.py.data()};
        correlateOddEven(around(p, rf), rf, h, out, stride);
        correlateEven(around(p + 2, rf), rf, fk.gauss.h.data(), wk.px.data(), stride);
        magnitudeRow(wk.ex.data(), wk.ey.data(), wk.edge.data(), stride);
        magnitudeRow(wk.px.data(), wk.py.data(), wk.point.data(), stride);
    }

    const Filters& f_;
    int w_, h_, planes_, slots_;
};

} // namespace

std::vector<float> flipMap(const RgbImage& ref, const RgbImage& test, double pixelsPerDegree, bool refSrgb,
                           bool testSrgb) {
    SD_CHECK(ref.width == test.width && ref.height == test.height);
    double ppd = pixelsPerDegree > 0 ? pixelsPerDegree : defaultPixelsPerDegree();
    constexpr float kQc = 0.7f;  // colour exponent
    constexpr float kPc = 0.4f;  // colour redistribution: errors below pc * cmax ...
    constexpr float kPt = 0.95f; // ... map to [0, pt], the rest to (pt, 1]

    const int w = ref.width, h = ref.height;
    const Filters filters = makeFilters(ppd);

    // Step 5: the largest colour difference, between Hunt-adjusted green and blue, raised to qc.
    const ColorMatrices& cm = colorMatrices();
    float green[3], blue[3];
    rgbToLab(cm, 0, 1, 0, green);
    rgbToLab(cm, 0, 0, 1, blue);
    huntAdjust(green);
    huntAdjust(blue);
    ErrorConstants k;
    k.qc = kQc;
    k.cmax = std::pow(hyab(green, blue), kQc);
    k.pccmax = kPc * k.cmax;
    k.pt = kPt;
    k.invSqrt2 = float(1.0 / std::sqrt(2.0));

    // Tiles: columns in pieces of at most 1024 (so a task's ring, 21 rows x 7 planes x 2 images at
    // the default viewing distance, stays within a core's cache) and rows in about four pieces per
    // thread, none shorter than 4R rows (each piece filters R extra rows along x at each end).
    std::vector<float> error(ref.pixelCount());
    if (error.empty()) return error;
    const int R = filters.radius;
    const int tilesX = (w + 1023) / 1024, tileW = (w + tilesX - 1) / tilesX;
    const int threads = tbb::this_task_arena::max_concurrency();
    const int tilesY = std::max(1, std::min((h + 4 * R - 1) / (4 * R), (4 * threads + tilesX - 1) / tilesX));
    const int tileH = (h + tilesY - 1) / tilesY;
    const RgbImage* images[2] = {&ref, &test};
    const bool srgb[2] = {refSrgb, testSrgb};
    const Pipeline pipeline(filters, w, h);
    tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY, 1), [&](const tbb::blocked_range<int>& tiles) {
        thread_local ImageWork work[2];
        for (int t = tiles.begin(); t < tiles.end(); ++t) {
            int tx = t % tilesX, ty = t / tilesX;
            int x0 = tx * tileW, x1 = std::min(w, x0 + tileW), y0 = ty * tileH, y1 = std::min(h, y0 + tileH);
            if (x0 < x1 && y0 < y1) pipeline.run(images, srgb, k, x0, x1, y0, y1, error.data(), work);
        }
    });
    return error;
}

} // namespace cmp
