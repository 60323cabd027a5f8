// SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) exactly as scikit-image 0.19 computes
// structural_similarity(a, b, data_range=1, gaussian_weights=True, sigma=1.5,
// use_sample_covariance=False, channel_axis=2):
//   - window: a Gaussian of sigma 1.5 truncated at 3.5 sigma, radius int(3.5 * 1.5 + 0.5) = 5, so an
//     11x11 window (skimage's win_size rule for gaussian_weights), weights normalized to sum 1;
//   - local moments by separable filtering with scipy.ndimage's mode 'reflect' (d c b a | a b c d);
//   - population covariance (cov_norm = 1), C1 = (0.01 R)^2, C2 = (0.03 R)^2 with R = 1;
//   - S = (2 ux uy + C1)(2 vxy + C2) / ((ux^2 + uy^2 + C1)(vx + vy + C2));
//   - mean of S after cropping (win_size - 1) / 2 = 5 pixels on every side, then over channels.
// Computed in double: vx = E[x^2] - E[x]^2 cancels, and C2 is only 9e-4.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "cmp/metrics.h"
#include "core/error.h"

namespace cmp {
namespace {

constexpr double kSigma = 1.5;
constexpr double kTruncate = 3.5;
constexpr int kRadius = int(kTruncate * kSigma + 0.5); // 5
constexpr int kWin = 2 * kRadius + 1;                   // 11
constexpr double kC1 = 0.01 * 0.01;
constexpr double kC2 = 0.03 * 0.03;
constexpr int kStrip = 64; // output rows per task: 10 extra horizontal rows each

std::array<double, kWin> gaussianWeights() {
    std::array<double, kWin> w{};
    double sum = 0;
    for (int k = -kRadius; k <= kRadius; ++k) {
        w[size_t(k + kRadius)] = std::exp(-0.5 * double(k) * double(k) / (kSigma * kSigma));
        sum += w[size_t(k + kRadius)];
    }
    for (double& v : w) v /= sum;
    return w;
}

// scipy.ndimage 'reflect': the edge value is repeated (half-sample symmetric), period 2n.
int reflect(int i, int n) {
    if (n == 1) return 0;
    int period = 2 * n;
    i %= period;
    if (i < 0) i += period;
    return i < n ? i : period - 1 - i;
}

struct StripSums {
    double sum = 0;
    size_t count = 0;
};

// The inner loops work on blocks of four columns in a generic vector (two SSE or one AVX register)
// and are built for AVX2 and the SSE2 baseline, the loader picking one; not AVX-512 or FMA, whose
// fused multiply-adds would round differently. Every sum adds its taps in kernel order from 0,
// as a scalar loop does, so the bits do not depend on the vector width.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define SD_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SD_VECTOR_CLONES
#endif
using D4 = double __attribute__((vector_size(32)));
constexpr int kLanes = 4;

// Horizontal pass of the five moments x, y, x^2, y^2, xy for one source row: pa, pb hold the row
// with kRadius reflected values on each side; out points at five rows of `width` doubles.
SD_VECTOR_CLONES void horizontalMoments(const double* pa, const double* pb, const double* w, int width,
                                        double* const out[5]) {
    int x = 0;
    for (; x + kLanes <= width; x += kLanes) {
        D4 hx = {}, hy = {}, hxx = {}, hyy = {}, hxy = {};
        for (int k = 0; k < kWin; ++k) {
            D4 va, vb;
            std::memcpy(&va, pa + x + k, sizeof va);
            std::memcpy(&vb, pb + x + k, sizeof vb);
            D4 ta = w[k] * va, tb = w[k] * vb; // (w a) a and (w a) b: the order of w * a * a
            hx += ta;
            hy += tb;
            hxx += ta * va;
            hyy += tb * vb;
            hxy += ta * vb;
        }
        std::memcpy(out[0] + x, &hx, sizeof hx);
        std::memcpy(out[1] + x, &hy, sizeof hy);
        std::memcpy(out[2] + x, &hxx, sizeof hxx);
        std::memcpy(out[3] + x, &hyy, sizeof hyy);
        std::memcpy(out[4] + x, &hxy, sizeof hxy);
    }
    for (; x < width; ++x) {
        double hx = 0, hy = 0, hxx = 0, hyy = 0, hxy = 0;
        for (int k = 0; k < kWin; ++k) {
            double va = pa[x + k], vb = pb[x + k];
            hx += w[k] * va;
            hy += w[k] * vb;
            hxx += w[k] * va * va;
            hyy += w[k] * vb * vb;
            hxy += w[k] * va * vb;
        }
        out[0][x] = hx;
        out[1][x] = hy;
        out[2][x] = hxx;
        out[3][x] = hyy;
        out[4][x] = hxy;
    }
}

// Vertical pass and the SSIM formula for one output row: rows[k][m] is moment m of the k-th of the
// kWin horizontally filtered rows around it.
SD_VECTOR_CLONES void verticalSsim(const double* const (*rows)[5], const double* w, int width, double* s) {
    int x = 0;
    for (; x + kLanes <= width; x += kLanes) {
        D4 u[5] = {};
        for (int k = 0; k < kWin; ++k)
            for (int m = 0; m < 5; ++m) {
                D4 v;
                std::memcpy(&v, rows[k][m] + x, sizeof v);
                u[m] += w[k] * v;
            }
        D4 vx = u[2] - u[0] * u[0];
        D4 vy = u[3] - u[1] * u[1];
        D4 vxy = u[4] - u[0] * u[1];
        D4 a1 = 2 * u[0] * u[1] + kC1, a2 = 2 * vxy + kC2;
        D4 b1 = u[0] * u[0] + u[1] * u[1] + kC1, b2 = vx + vy + kC2;
        D4 r = (a1 * a2) / (b1 * b2);
        std::memcpy(s + x, &r, sizeof r);
    }
    for (; x < width; ++x) {
        double u[5] = {};
        for (int k = 0; k < kWin; ++k)
            for (int m = 0; m < 5; ++m) u[m] += w[k] * rows[k][m][x];
        double vx = u[2] - u[0] * u[0];
        double vy = u[3] - u[1] * u[1];
        double vxy = u[4] - u[0] * u[1];
        double a1 = 2 * u[0] * u[1] + kC1, a2 = 2 * vxy + kC2;
        double b1 = u[0] * u[0] + u[1] * u[1] + kC1, b2 = vx + vy + kC2;
        s[x] = (a1 * a2) / (b1 * b2);
    }
}

// S over rows [y0, y1) of one channel; calls visit(y, row of S) per output row. The horizontal
// moments live in a ring of kWin rows (five moments each, under 1 MB at 1920 wide), so the
// vertical pass reads from cache; each task reuses its thread's buffers.
template <class Visit>
void ssimRows(const float* a, const float* b, int width, int height, int y0, int y1, Visit&& visit) {
    static const std::array<double, kWin> w = gaussianWeights();
    const size_t W = size_t(width);
    thread_local std::vector<double> ring, pa, pb, s;
    thread_local std::vector<int> colIndex;
    ring.resize(5 * size_t(kWin) * W);
    pa.resize(W + 2 * kRadius);
    pb.resize(W + 2 * kRadius);
    s.resize(W);
    colIndex.resize(W + 2 * kRadius);
    for (int i = 0; i < width + 2 * kRadius; ++i) colIndex[size_t(i)] = reflect(i - kRadius, width);
    auto slot = [&](int v, int m) { return &ring[(size_t(((v % kWin) + kWin) % kWin) * 5 + size_t(m)) * W]; };
    // The horizontal moments of virtual row v (source row reflect(v)) into its ring slot.
    auto horizontal = [&](int v) {
        int sy = reflect(v, height);
        const float* ra = a + size_t(sy) * W;
        const float* rb = b + size_t(sy) * W;
        for (size_t i = 0; i < pa.size(); ++i) {
            pa[i] = ra[colIndex[i]];
            pb[i] = rb[colIndex[i]];
        }
        double* const out[5] = {slot(v, 0), slot(v, 1), slot(v, 2), slot(v, 3), slot(v, 4)};
        horizontalMoments(pa.data(), pb.data(), w.data(), width, out);
    };
    for (int v = y0 - kRadius; v < y0 + kRadius; ++v) horizontal(v);
    const double* rows[kWin][5];
    for (int y = y0; y < y1; ++y) {
        horizontal(y + kRadius);
        for (int k = 0; k < kWin; ++k)
            for (int m = 0; m < 5; ++m) rows[k][m] = slot(y - kRadius + k, m);
        verticalSsim(rows, w.data(), width, s.data());
        visit(y, s.data());
    }
}

} // namespace

double ssimChannel(const std::vector<float>& ref, const std::vector<float>& test, int width, int height,
                   const Mask& mask, std::vector<float>* map) {
    SD_CHECK(ref.size() == size_t(width) * size_t(height) && test.size() == ref.size());
    if (map) map->assign(ref.size(), 1.0f);
    int strips = (height + kStrip - 1) / kStrip;
    StripSums total = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, strips, 1), StripSums{},
        [&](const tbb::blocked_range<int>& range, StripSums acc) {
            for (int s = range.begin(); s < range.end(); ++s) {
                int y0 = s * kStrip, y1 = std::min(height, y0 + kStrip);
                ssimRows(ref.data(), test.data(), width, height, y0, y1, [&](int y, const double* row) {
                    if (map)
                        for (int x = 0; x < width; ++x) (*map)[size_t(y) * width + x] = float(row[x]);
                    // skimage's crop(S, pad): the mean only covers rows and columns pad .. n - pad - 1.
                    if (y < kRadius || y >= height - kRadius) return;
                    double rowSum = 0;
                    size_t count = 0;
                    for (int x = kRadius; x < width - kRadius; ++x) {
                        if (!mask.kept(size_t(y) * width + x)) continue;
                        rowSum += row[x];
                        ++count;
                    }
                    acc.sum += rowSum;
                    acc.count += count;
                });
            }
            return acc;
        },
        [](StripSums a, const StripSums& b) {
            a.sum += b.sum;
            a.count += b.count;
            return a;
        });
    if (total.count == 0) return std::nan("");
    return total.sum / double(total.count);
}

std::vector<float> ssimMap(const RgbImage& ref, const RgbImage& test) {
    size_t n = ref.pixelCount();
    std::vector<float> mean(n, 0.0f), channel;
    Mask all;
    for (int c = 0; c < 3; ++c) {
        ssimChannel(ref.plane(c), test.plane(c), ref.width, ref.height, all, &channel);
        for (size_t i = 0; i < n; ++i) mean[i] += channel[i] / 3.0f;
    }
    return mean;
}

} // namespace cmp
