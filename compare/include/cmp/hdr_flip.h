#pragma once
// HDR-FLIP (Andersson et al., "Visualizing Errors in Rendered High Dynamic Range Images", 2021): the
// LDR-FLIP error of the two linear images tone mapped at a range of exposures, the largest per pixel.
// The range comes from the reference: from the exposure at which the tone curve maps its largest
// luminance to 0.85 to the one at which it maps its median there, in steps of at most one stop.
#include <string>
#include <vector>

#include "cmp/metrics.h"

namespace cmp {

enum class Tonemapper { Aces, Hable, Reinhard };
const char* toString(Tonemapper tonemapper);          // "aces", "hable", "reinhard"
Tonemapper parseTonemapper(const std::string& name);  // throws core::Error (exit 2) naming the allowed names

// The tone curve of one value (increasing; clamped to [0, 1] by the caller): ACES (Narkowicz's fit),
// Hable's filmic curve (white point 11.2, exposure bias 2), Reinhard x / (1 + x). Applied per channel,
// except Reinhard, which scales a colour by 1 / (1 + its luminance).
double tonemap(Tonemapper tonemapper, double x);

struct ExposureRange {
    double start = 0, stop = 0; // stops
    int count = 2;              // max(2, ceil(stop - start)), evenly spaced from start to stop
};
// The range of the reference (linear RGB; luminance Y of CIE XYZ from Rec. 709 primaries). NaN and
// infinite values are left out of the luminance's median and maximum.
ExposureRange exposureRange(const RgbImage& reference, Tonemapper tonemapper);

struct HdrFlip {
    Tonemapper tonemapper = Tonemapper::Aces;
    ExposureRange range;
    std::vector<float> map;         // width * height: the largest LDR-FLIP error over the exposures
    std::vector<float> exposureMap; // width * height: index of the exposure giving it / (count - 1)
    double mean = 0;                // of map over the mask (filled by the caller that has the mask)
};

// HDR-FLIP of two linear images of equal size (pixelsPerDegree 0: defaultPixelsPerDegree()).
HdrFlip hdrFlip(const RgbImage& ref, const RgbImage& test, Tonemapper tonemapper, double pixelsPerDegree = 0);

} // namespace cmp
