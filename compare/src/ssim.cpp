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
#include "core/vector_clones.h"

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

// The inner loops work on blocks of eight columns in a generic vector (one AVX-512, two AVX or four
// SSE registers) and are built for AVX-512, AVX2 and the SSE2 baseline, the loader picking one.
// The rows are padded to whole blocks, so every column goes through the same operations in the
// same order, and the file is compiled without floating-point contraction (compare/CMakeLists.txt):
// the bits do not depend on the CPU (tests/cmp_vector_paths_test.cpp). The Gaussian window is even, w[kRadius - d] = w[kRadius + d],
// so each pass adds the pairs at distance d = kRadius .. 1, weighted once, then the centre.
// SD_VECTOR_CLONES (core/vector_clones.h) makes the clones; SHADEDIFF_NO_VECTOR_CLONES the baseline alone.
using D8 = double __attribute__((vector_size(64)));
constexpr int kLanes = 8;

[[gnu::always_inline]] inline D8 load(const double* p) {
    D8 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// The formula needs the two variances only as their sum, vx + vy = E[x^2 + y^2] - ux^2 - uy^2, so
// four moments are filtered: x, y, x^2 + y^2 and xy.
constexpr int kMoments = 4;

// Horizontal pass of the four moments for one source row: in[0], in[1] hold the row of each image
// with kRadius reflected values on each side (n + 2 kRadius values), in[2], in[3] receive x^2 + y^2
// and xy; out points at four rows of n doubles. n: a multiple of kLanes.
SD_VECTOR_CLONES void horizontalMoments(double* const in[kMoments], const double* w, int n,
                                        double* const out[kMoments]) {
    for (int i = 0; i < n + 2 * kRadius; ++i) {
        double a = in[0][i], b = in[1][i];
        in[2][i] = a * a + b * b;
        in[3][i] = a * b;
    }
    for (int x = 0; x < n; x += kLanes) {
        for (int m = 0; m < kMoments; ++m) {
            const double* c = in[m] + x + kRadius;
            D8 acc = {};
            for (int d = kRadius; d >= 1; --d) acc += w[kRadius + d] * (load(c - d) + load(c + d));
            acc += w[kRadius] * load(c);
            std::memcpy(out[m] + x, &acc, sizeof acc);
        }
    }
}

// Vertical pass and the SSIM formula for one output row: rows[k][m] is moment m of the k-th of the
// kWin horizontally filtered rows around it. n: a multiple of kLanes.
SD_VECTOR_CLONES void verticalSsim(const double* const (*rows)[kMoments], const double* w, int n, double* s) {
    for (int x = 0; x < n; x += kLanes) {
        D8 u[kMoments];
        for (int m = 0; m < kMoments; ++m) {
            D8 acc = {};
            for (int d = kRadius; d >= 1; --d)
                acc += w[kRadius + d] * (load(rows[kRadius - d][m] + x) + load(rows[kRadius + d][m] + x));
            u[m] = acc + w[kRadius] * load(rows[kRadius][m] + x);
        }
        D8 ux2 = u[0] * u[0] + u[1] * u[1];
        D8 vxPlusVy = u[2] - ux2;
        D8 vxy = u[3] - u[0] * u[1];
        D8 a1 = 2 * u[0] * u[1] + kC1, a2 = 2 * vxy + kC2;
        D8 b1 = ux2 + kC1, b2 = vxPlusVy + kC2;
        D8 r = (a1 * a2) / (b1 * b2);
        std::memcpy(s + x, &r, sizeof r);
    }
}

// S over rows [y0, y1) of one channel; calls visit(y, row of S) per output row. The horizontal
// moments live in a ring of kWin rows (four moments each, under 1 MB at 1920 wide), so the
// vertical pass reads from cache; each task reuses its thread's buffers.
template <class Visit>
void ssimRows(const float* a, const float* b, int width, int height, int y0, int y1, Visit&& visit) {
    static const std::array<double, kWin> w = gaussianWeights();
    const int n = (width + kLanes - 1) / kLanes * kLanes; // columns past the image: reflected values
    const size_t N = size_t(n), W = size_t(width), P = N + 2 * kRadius;
    thread_local std::vector<double> ring, padded, s;
    thread_local std::vector<int> colIndex;
    ring.resize(kMoments * size_t(kWin) * N);
    padded.resize(kMoments * P);
    s.resize(N);
    colIndex.resize(P);
    for (size_t i = 0; i < P; ++i) colIndex[i] = reflect(int(i) - kRadius, width);
    double* const in[kMoments] = {&padded[0], &padded[P], &padded[2 * P], &padded[3 * P]};
    auto slot = [&](int v, int m) {
        return &ring[(size_t(((v % kWin) + kWin) % kWin) * kMoments + size_t(m)) * N];
    };
    // The horizontal moments of virtual row v (source row reflect(v)) into its ring slot.
    auto horizontal = [&](int v) {
        int sy = reflect(v, height);
        const float* ra = a + size_t(sy) * W;
        const float* rb = b + size_t(sy) * W;
        for (size_t i = 0; i < kRadius; ++i) {
            in[0][i] = ra[colIndex[i]];
            in[1][i] = rb[colIndex[i]];
        }
        for (size_t i = kRadius; i < kRadius + W; ++i) { // colIndex[i] = i - kRadius
            in[0][i] = ra[i - kRadius];
            in[1][i] = rb[i - kRadius];
        }
        for (size_t i = kRadius + W; i < P; ++i) {
            in[0][i] = ra[colIndex[i]];
            in[1][i] = rb[colIndex[i]];
        }
        double* const out[kMoments] = {slot(v, 0), slot(v, 1), slot(v, 2), slot(v, 3)};
        horizontalMoments(in, w.data(), n, out);
    };
    for (int v = y0 - kRadius; v < y0 + kRadius; ++v) horizontal(v);
    const double* rows[kWin][kMoments];
    for (int y = y0; y < y1; ++y) {
        horizontal(y + kRadius);
        for (int k = 0; k < kWin; ++k)
            for (int m = 0; m < kMoments; ++m) rows[k][m] = slot(y - kRadius + k, m);
        verticalSsim(rows, w.data(), n, s.data());
        visit(y, s.data());
    }
}

} // namespace

double ssimChannel(const std::vector<float>& ref, const std::vector<float>& test, int width, int height,
                   const Mask& mask, std::vector<float>* map) {
    SD_CHECK(ref.size() == size_t(width) * size_t(height) && test.size() == ref.size());
    if (map) map->assign(ref.size(), 1.0f);
    int strips = (height + kStrip - 1) / kStrip;
    StripSums total = tbb::parallel_deterministic_reduce(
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
