#pragma once
// Error visualisations written as 8-bit sRGB images: a heat map with a labelled colour bar, a signed
// map and a montage. Every image returned here holds sRGB-encoded values in [0, 1] (linear = false),
// ready for core::writeImage; RGB channels "R", "G", "B".
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "cmp/metrics.h"

namespace cmp {

// The magma colour map (matplotlib's), t in [0, 1] clamped; returns sRGB-encoded RGB in [0, 1].
glm::vec3 magma(float t);

// Draws text with the built-in 5x7 bitmap font (digits, letters, ". - + : / % ( ) =" and space;
// lower case drawn as upper case) at pixel (x, y) = top-left, `scale` pixels per font pixel.
void drawText(core::Image& image, int x, int y, const std::string& text, glm::vec3 color, int scale = 1);
// Width in pixels of `text` at `scale`.
int textWidth(const std::string& text, int scale = 1);

// A new RGB image of the given size filled with `color` (sRGB-encoded).
core::Image makeCanvas(int width, int height, glm::vec3 color);

// The error map through magma, values / maxValue (maxValue <= 0: the map's maximum), with a colour
// bar on the right labelled 0, maxValue/2, maxValue and `label` (e.g. "flip", "abs error"), and
// `unit` (e.g. "linear lum.") above the label when given; the map's pixels do not depend on it.
core::Image heatmap(const std::vector<float>& error, int width, int height, float maxValue,
                    const std::string& label, const std::string& unit = "");

// Signed difference of luminance (test - ref): blue where the test is darker, orange where it is
// brighter, black where equal, full saturation at |d| >= scale (scale <= 0: the max |d|); with a bar,
// and `unit` above it when given.
core::Image signedMap(const RgbImage& ref, const RgbImage& test, float scale = 0, const std::string& unit = "");

// Linear RGB -> sRGB-encoded display image (clamped), for montages and reports.
core::Image displayImage(const RgbImage& image, bool alreadySrgb);

// reference | test | error side by side with a label above each panel.
core::Image montage(const core::Image& refDisplay, const core::Image& testDisplay,
                    const core::Image& errorDisplay, const std::string& refLabel = "reference",
                    const std::string& testLabel = "test", const std::string& errorLabel = "error");

} // namespace cmp
