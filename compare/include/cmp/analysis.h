#pragma once
// Highlight analysis of one AOV layer (specular, diffuse): where the reference's bright regions are,
// and how much of their energy the test keeps. Luminance is Rec. 709 (0.2126, 0.7152, 0.0722) of
// the layer's linear RGB.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cmp/metrics.h"

namespace cmp {

// One connected highlight (8-connectivity) of the reference.
struct Highlight {
    double centroidX = 0;    // pixels, luminance-weighted, x to the right (pixel centre = x + 0.5)
    double centroidY = 0;    // pixels, y downwards
    size_t area = 0;         // pixels
    double refPeak = 0;      // max reference luminance over the highlight
    double testPeak = 0;     // max test luminance over the same pixels
    double refEnergy = 0;    // sum of reference luminance over the highlight
    double testEnergy = 0;   // sum of test luminance over the same pixels
    double energyLost = 0;   // 1 - testEnergy / refEnergy (negative when the test is brighter)
    bool missed = false;     // testPeak < 0.5 * refPeak
    // Mesh vertices inside the highlight: the sum of AnalysisOptions::vertexCounts over its pixels
    // (-1: unknown, no counts given).
    long long vertices = -1;
};

struct AnalysisOptions {
    double threshold = 0.1;  // highlight pixels: reference luminance >= threshold * its maximum
    size_t minArea = 1;      // smaller components are ignored (still counted in `loss`)
    double floor = 0;        // absolute: a maximum below it is float noise, no highlight (loss 0)
    // Optional: how many mesh vertices each pixel holds (width * height, row 0 at the top; empty =
    // unknown). Given, every highlight counts the vertices inside it (Highlight::vertices).
    std::vector<uint32_t> vertexCounts;
};

// compareImages sets AnalysisOptions::floor to this fraction of the layer's maximum over the whole
// reference image, so an object whose own maximum is only float noise (a floor lit by a highlight
// off-screen: 1e-18) has no highlight instead of a loss of -1e16.
inline constexpr double kHighlightFloor = 1e-6;

struct LayerAnalysis {
    std::string layer;              // "specular", "diffuse", ...
    double threshold = 0.1;         // as used
    double refMax = 0;              // max reference luminance over the mask
    size_t highlightPixels = 0;     // pixels at or over threshold * refMax (in the mask)
    double refEnergy = 0;           // sum over highlight pixels
    double testEnergy = 0;
    double loss = 0;                // 1 - testEnergy / refEnergy over highlight pixels (0 without a highlight, NaN on an empty mask)
    int highlightsMissed = 0;       // highlights whose test peak is below half the reference's
    bool noHighlight = false;       // refMax is 0 or below AnalysisOptions::floor: nothing to lose
    std::vector<Highlight> highlights; // largest reference energy first
    std::vector<float> lostEnergy;  // width * height: max(refLum - testLum, 0) on every masked pixel
    int width = 0;
    int height = 0;
};

// Coverage mismatch split by where it lies. A pixel is mismatched when the two images see
// different objects there (object.id), or, when both carry depth.Z, the same object at view depths
// more than kSurfaceGap apart (relative): a farther surface of it. An image has an edge at a pixel
// whose 8-neighbourhood holds another id or, with depth, the same object more than kSurfaceGap
// nearer or farther where neither side's surface, extrapolated (inverse depth, affine across a
// plane), reaches the other within kSurfaceGap: a step, not a grazing surface. A mismatched pixel within 1 pixel (8-neighbourhood) of an edge in both images
// lies in the silhouette band: the two renderers put an outline a pixel apart, as sampling does.
// Anywhere else it is interior: one side sees another object or a farther surface where the other
// shows no outline nearby, as through a hole in a mesh.
inline constexpr double kSurfaceGap = 0.02;

// Whether two view depths of one object are different surfaces: they differ by more than
// kSurfaceGap of the larger.
bool surfacesApart(double a, double b);

struct CoveragePixel {
    int x = 0, y = 0;                    // pixel, row 0 at the top
    uint32_t refObject = 0, testObject = 0; // object ids (0 = background)
    float refDepth = 0, testDepth = 0;   // view depth (0 without depth layers)
};

struct CoverageSplit {
    bool fromObjectIds = false; // both images carry object.id (otherwise every count is 0)
    bool fromDepth = false;     // both carry depth.Z too: farther surfaces of one object are found
    size_t silhouette = 0;      // pixels whose object id differs, in the silhouette band
    size_t interior = 0;        // interior mismatched pixels: another object or a farther surface
    size_t interiorDepth = 0;   // of those, the same object at a different depth
    std::vector<CoveragePixel> examples; // the first interior pixels in row order (at most 8)
};

// The split of two images of equal size (each as core::readImage or core::frameAllLayers gives it).
CoverageSplit splitCoverage(const core::Image& ref, const core::Image& test);

// Connected components of `on` (8-connectivity), labels 1..n (0 = off); returns n.
int labelComponents(const std::vector<uint8_t>& on, int width, int height, std::vector<int>& labels);

// Rec. 709 luminance per pixel.
std::vector<float> luminance(const RgbImage& image);

// The analysis of one layer's RGB (ref and test the same size), over `mask`.
LayerAnalysis analyzeLayer(const RgbImage& ref, const RgbImage& test, const Mask& mask,
                           const std::string& layerName, const AnalysisOptions& options = {});

} // namespace cmp
