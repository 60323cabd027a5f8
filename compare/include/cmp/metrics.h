#pragma once
// Per-pixel image metrics of docs/cli.md (mae, rmse, psnr, max_abs, ssim, flip) over the RGB channels
// of the pixels in a mask. Images here are planar float RGB, row 0 = top, as every image file.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <array>
#include <vector>

#include "core/image.h"

namespace cmp {

enum class Metric { Mae, Rmse, Psnr, MaxAbs, Ssim, Flip };
inline constexpr int kMetricCount = 6;

const char* toString(Metric metric);                 // "mae", "rmse", "psnr", "max_abs", "ssim", "flip"
Metric parseMetric(const std::string& name);         // throws core::Error (exit 2) naming the allowed names
std::vector<Metric> parseMetricList(const std::string& list); // "mae,ssim" (comma-separated, no duplicates kept)
const std::vector<Metric>& allMetrics();             // the six, in the order above
bool higherIsBetter(Metric metric);                  // true for psnr and ssim (lower is worse)

enum class MaskMode { All, Covered, Interior };
const char* toString(MaskMode mode);                 // "all", "covered", "interior"
MaskMode parseMaskMode(const std::string& name);     // throws core::Error (exit 2)

// Three planes of width * height floats each, row 0 = top. Values as stored (normalized to [0, 1]
// for integer formats) unless a conversion is noted by the caller.
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<float> r, g, b;
    size_t pixelCount() const { return size_t(width) * size_t(height); }
    const std::vector<float>& plane(int c) const { return c == 0 ? r : (c == 1 ? g : b); }
    std::vector<float>& plane(int c) { return c == 0 ? r : (c == 1 ? g : b); }
};

// The RGB of `layer` ("" or "color" = the total R, G, B; else "<layer>.R/.G/.B"); a one-channel
// image is replicated to three. Throws core::Error (exit 2) naming `displayName` when absent.
RgbImage extractRgb(const core::Image& image, const std::string& layer, const std::string& displayName);
// True when `image` has the three channels of `layer` (same naming as extractRgb).
bool hasLayer(const core::Image& image, const std::string& layer);
// Why `image` has no usable `layer`: "" when it has one, else "no RGB channels", "no layer 'x'", or
// a two-channel layer (compare takes 1 channel as grey or 3 as RGB, never one of two unsaid).
std::string layerProblem(const core::Image& image, const std::string& layer);
// The channels of a file (by name) that a comparison of `layer` uses: that layer, specular, diffuse
// object.id and depth.Z, or what layerProblem needs to explain their absence (core::readImage's selector).
std::vector<int> channelsUsed(const std::vector<std::string>& names, const std::string& layer);

// The exact sRGB decode (IEC 61966-2-1), per value: core::srgbToLinear (core/texture.h, beside its
// inverse core::linearToSrgb, the one encode).
float srgbToLinear(float encoded);
void srgbToLinear(RgbImage& image); // in place, every plane
// The 256 8-bit codes as float readers store them, k / 255 by division or k * (1 / 255) by
// multiplication (OpenImageIO's conversion: one ulp off the quotient for about a third of the codes),
// and the decode of each: srgbToLinear(k / 255). A value equal to either form is read as code k.
struct SrgbCodes {
    std::array<float, 256> divided, multiplied, linear;
    // The code whose stored value is exactly v (either form), or -1 (NaN included).
    int codeOf(float v) const {
        float c = v * 255.0f;
        bool inRange = c >= 0.0f && c <= 255.0f;
        int k = inRange ? int(c + 0.5f) : 0;
        return inRange && (divided[size_t(k)] == v || multiplied[size_t(k)] == v) ? k : -1;
    }
};
const SrgbCodes& srgbCodes();

// A pixel mask: 1 = the pixel counts. Empty vector = every pixel counts.
struct Mask {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> keep;       // width * height, or empty for "all"
    size_t coverageMismatch = 0;     // pixels whose object id differs between the two images
    bool fromObjectIds = false;      // false when the images carry no object.id (mode fell back to all)
    size_t count() const;            // pixels kept
    bool kept(size_t i) const { return keep.empty() || keep[i] != 0; }
};

// Object ids per pixel (the `object.id` channel), or nullopt when the image has none.
std::optional<std::vector<uint32_t>> objectIds(const core::Image& image);
// covered: pixels where both see the same object (id, background included); interior: also drops
// every pixel within 1 pixel (8-neighbourhood) of a change of object id in either image. Without
// ids in both, every pixel is kept (fromObjectIds = false). coverageMismatch counted in every mode.
Mask buildMask(const std::vector<uint32_t>* refIds, const std::vector<uint32_t>* testIds, int width,
               int height, MaskMode mode);

// Every metric value; a metric not asked for stays nullopt. psnr is +inf when mse == 0. NaN or inf
// in either image makes the metrics that see it NaN (no number over such pixels can be trusted,
// and a NaN fails every threshold: cmp::judge): mae, rmse, psnr and max_abs when such a pixel is in
// the mask, ssim and flip (whose filters read every pixel) when it is anywhere in the image.
struct Metrics {
    std::optional<double> mae, rmse, psnr, maxAbs, ssim, flip;
    bool identical = false;          // mse == 0 over the mask
    size_t pixels = 0;               // pixels in the mask
    // Pixels of the whole image with a NaN (else an infinite) value in a compared channel, per image.
    size_t refNan = 0, refInf = 0, testNan = 0, testInf = 0;
    size_t nonFinite() const { return refNan + refInf + testNan + testInf; }
    std::optional<double> get(Metric metric) const;
};

struct MetricOptions {
    std::vector<Metric> metrics = allMetrics();
    // How FLIP reads each input: true = the values are sRGB-encoded (8-bit files) and are decoded,
    // false = linear, clamped to [0, 1].
    bool refIsSrgb = false;
    bool testIsSrgb = false;
    double flipPixelsPerDegree = 0;  // 0: the reference tool's default, 3840 * pi / 180 (~67)
};

// The metrics of `test` against `ref` (same size) over `mask`. ssim and flip are computed on the
// whole image (their filters see every pixel) and averaged over the mask (ssim also drops its
// 5-pixel border). Preconditions: equal sizes, mask empty or of the same size.
Metrics computeMetrics(const RgbImage& ref, const RgbImage& test, const Mask& mask,
                       const MetricOptions& options);

// Building blocks, each over the whole image, row 0 = top, width * height values.
// Mean over the three channels of the SSIM map (Wang 2004, scikit-image's gaussian_weights rule).
std::vector<float> ssimMap(const RgbImage& ref, const RgbImage& test);
// SSIM of one channel averaged over the map with its (win_size-1)/2 = 5 pixel border cropped, over
// the mask's pixels (all when empty).
double ssimChannel(const std::vector<float>& ref, const std::vector<float>& test, int width, int height,
                   const Mask& mask, std::vector<float>* map = nullptr);
// The LDR-FLIP error map in [0, 1]. FLIP sees linear RGB in [0, 1]: an image flagged sRGB is
// decoded first; every value is then clamped to [0, 1], NaN read as 0.
std::vector<float> flipMap(const RgbImage& ref, const RgbImage& test, double pixelsPerDegree = 0,
                           bool refSrgb = false, bool testSrgb = false);
// The reference tool's default: a 0.7 m wide 4K monitor seen from 0.7 m.
double defaultPixelsPerDegree();

// Per-pixel error of a metric for heat maps, >= 0, larger = worse: mae -> mean |d| over RGB,
// rmse/psnr -> mean d^2 over RGB, max_abs -> max |d|, ssim -> 1 - mean SSIM, flip -> the FLIP map.
std::vector<float> errorMap(const RgbImage& ref, const RgbImage& test, Metric metric,
                            const MetricOptions& options);

} // namespace cmp
