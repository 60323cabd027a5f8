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
constexpr int kStrip = 48; // output rows per task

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

// S over rows [y0, y1) of one channel; calls visit(y, row of S) per output row.
template <class Visit>
void ssimRows(const float* a, const float* b, int width, int height, int y0, int y1, Visit&& visit) {
    static const std::array<double, kWin> w = gaussianWeights();
    int rows = (y1 - y0) + 2 * kRadius;
    size_t W = size_t(width);
    // Horizontal pass of the five moments x, y, x^2, y^2, xy for the rows the strip needs.
    std::vector<double> h(5 * size_t(rows) * W);
    std::vector<double> pa(W + 2 * kRadius), pb(W + 2 * kRadius);
    std::vector<int> colIndex(W + 2 * kRadius);
    for (int i = 0; i < width + 2 * kRadius; ++i) colIndex[size_t(i)] = reflect(i - kRadius, width);
    for (int r = 0; r < rows; ++r) {
        int sy = reflect(y0 - kRadius + r, height);
        const float* ra = a + size_t(sy) * W;
        const float* rb = b + size_t(sy) * W;
        for (size_t i = 0; i < pa.size(); ++i) {
            pa[i] = ra[colIndex[i]];
            pb[i] = rb[colIndex[i]];
        }
        double* hx = &h[(0 * size_t(rows) + size_t(r)) * W];
        double* hy = &h[(1 * size_t(rows) + size_t(r)) * W];
        double* hxx = &h[(2 * size_t(rows) + size_t(r)) * W];
        double* hyy = &h[(3 * size_t(rows) + size_t(r)) * W];
        double* hxy = &h[(4 * size_t(rows) + size_t(r)) * W];
        std::fill(hx, hx + W, 0.0);
        std::fill(hy, hy + W, 0.0);
        std::fill(hxx, hxx + W, 0.0);
        std::fill(hyy, hyy + W, 0.0);
        std::fill(hxy, hxy + W, 0.0);
        for (int k = 0; k < kWin; ++k) {
            double wk = w[size_t(k)];
            const double* sa = &pa[size_t(k)];
            const double* sb = &pb[size_t(k)];
            for (size_t x = 0; x < W; ++x) {
                double va = sa[x], vb = sb[x];
                hx[x] += wk * va;
                hy[x] += wk * vb;
                hxx[x] += wk * va * va;
                hyy[x] += wk * vb * vb;
                hxy[x] += wk * va * vb;
            }
        }
    }
    // Vertical pass and the SSIM formula.
    std::vector<double> ux(W), uy(W), uxx(W), uyy(W), uxy(W), s(W);
    for (int y = y0; y < y1; ++y) {
        std::fill(ux.begin(), ux.end(), 0.0);
        std::fill(uy.begin(), uy.end(), 0.0);
        std::fill(uxx.begin(), uxx.end(), 0.0);
        std::fill(uyy.begin(), uyy.end(), 0.0);
        std::fill(uxy.begin(), uxy.end(), 0.0);
        for (int k = 0; k < kWin; ++k) {
            double wk = w[size_t(k)];
            size_t r = size_t(y - y0 + k);
            const double* hx = &h[(0 * size_t(rows) + r) * W];
            const double* hy = &h[(1 * size_t(rows) + r) * W];
            const double* hxx = &h[(2 * size_t(rows) + r) * W];
            const double* hyy = &h[(3 * size_t(rows) + r) * W];
            const double* hxy = &h[(4 * size_t(rows) + r) * W];
            for (size_t x = 0; x < W; ++x) {
                ux[x] += wk * hx[x];
                uy[x] += wk * hy[x];
                uxx[x] += wk * hxx[x];
                uyy[x] += wk * hyy[x];
                uxy[x] += wk * hxy[x];
            }
        }
        for (size_t x = 0; x < W; ++x) {
            double vx = uxx[x] - ux[x] * ux[x];
            double vy = uyy[x] - uy[x] * uy[x];
            double vxy = uxy[x] - ux[x] * uy[x];
            double a1 = 2 * ux[x] * uy[x] + kC1, a2 = 2 * vxy + kC2;
            double b1 = ux[x] * ux[x] + uy[x] * uy[x] + kC1, b2 = vx + vy + kC2;
            s[x] = (a1 * a2) / (b1 * b2);
        }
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
