// Error visualisations: magma heat maps with a labelled colour bar, signed maps, montages, and the
// tiny bitmap font that labels them (so no font library is needed).
#include "cmp/maps.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "core/texture.h"

namespace cmp {
namespace {

#include "font.inc"

constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = 6; // 1 pixel between glyphs

const Glyph& glyphFor(char c) {
    char u = char(std::toupper(static_cast<unsigned char>(c)));
    for (const Glyph& g : kGlyphs)
        if (g.c == u) return g;
    for (const Glyph& g : kGlyphs)
        if (g.c == '?') return g;
    return kGlyphs[0];
}

// matplotlib's magma sampled at 33 evenly spaced points (sRGB-encoded), linearly interpolated.
constexpr std::array<glm::vec3, 33> kMagma = {{
    {0.0015f, 0.0005f, 0.0139f}, {0.0137f, 0.0118f, 0.0687f}, {0.0396f, 0.0311f, 0.1335f},
    {0.0743f, 0.0520f, 0.2027f}, {0.1131f, 0.0655f, 0.2768f}, {0.1590f, 0.0684f, 0.3527f},
    {0.2117f, 0.0620f, 0.4186f}, {0.2654f, 0.0602f, 0.4618f}, {0.3167f, 0.0717f, 0.4854f},
    {0.3660f, 0.0903f, 0.4980f}, {0.4147f, 0.1104f, 0.5047f}, {0.4635f, 0.1299f, 0.5077f},
    {0.5128f, 0.1482f, 0.5076f}, {0.5629f, 0.1654f, 0.5047f}, {0.6136f, 0.1818f, 0.4985f},
    {0.6649f, 0.1981f, 0.4888f}, {0.7164f, 0.2150f, 0.4753f}, {0.7674f, 0.2337f, 0.4578f},
    {0.8169f, 0.2559f, 0.4365f}, {0.8633f, 0.2837f, 0.4124f}, {0.9043f, 0.3196f, 0.3881f},
    {0.9372f, 0.3649f, 0.3686f}, {0.9609f, 0.4183f, 0.3596f}, {0.9767f, 0.4762f, 0.3645f},
    {0.9867f, 0.5356f, 0.3822f}, {0.9928f, 0.5949f, 0.4103f}, {0.9961f, 0.6537f, 0.4462f},
    {0.9973f, 0.7118f, 0.4882f}, {0.9969f, 0.7696f, 0.5349f}, {0.9951f, 0.8271f, 0.5857f},
    {0.9924f, 0.8843f, 0.6401f}, {0.9894f, 0.9415f, 0.6975f}, {0.9871f, 0.9914f, 0.7495f},
}};

const glm::vec3 kWhite{1.0f}, kPanel{0.12f}, kDarker{0.25f, 0.55f, 1.0f}, kBrighter{1.0f, 0.55f, 0.1f};

void setPixel(core::Image& im, int x, int y, glm::vec3 c) {
    if (x < 0 || y < 0 || x >= im.width || y >= im.height) return;
    float* p = &im.pixels[(size_t(y) * im.width + x) * 3];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
}

std::string formatValue(float v) {
    char buf[32];
    if (v != 0 && (std::fabs(v) < 1e-3f || std::fabs(v) >= 1e4f)) std::snprintf(buf, sizeof buf, "%.1e", double(v));
    else std::snprintf(buf, sizeof buf, "%.3g", double(v));
    return buf;
}

// Copies `src` (3 channels) into `dst` at (x0, y0).
void blit(core::Image& dst, const core::Image& src, int x0, int y0) {
    for (int y = 0; y < src.height; ++y)
        for (int x = 0; x < src.width; ++x) {
            const float* p = &src.pixels[(size_t(y) * src.width + x) * 3];
            setPixel(dst, x0 + x, y0 + y, {p[0], p[1], p[2]});
        }
}

// A vertical colour bar at (x0, y0) of size w x h, colour(t) with t = 1 at the top, and labels
// (value strings at t = 1, 0.5, 0) to its right; `title` above it and `unit` (if any) above that.
template <class ColorOf>
void drawBar(core::Image& im, int x0, int y0, int w, int h, ColorOf colorOf,
             const std::array<std::string, 3>& labels, const std::string& title, const std::string& unit) {
    drawText(im, x0, y0 - 19, unit, kWhite);
    drawText(im, x0, y0 - 11, title, kWhite);
    for (int y = 0; y < h; ++y) {
        float t = h > 1 ? 1.0f - float(y) / float(h - 1) : 1.0f;
        glm::vec3 c = colorOf(t);
        for (int x = 0; x < w; ++x) setPixel(im, x0 + x, y0 + y, c);
    }
    int tx = x0 + w + 4;
    drawText(im, tx, y0, labels[0], kWhite);
    drawText(im, tx, y0 + h / 2 - kGlyphH / 2, labels[1], kWhite);
    drawText(im, tx, y0 + h - kGlyphH, labels[2], kWhite);
}

constexpr int kBarMinHeight = 80; // canvas height that keeps the bar's three labels apart

} // namespace

glm::vec3 magma(float t) {
    if (!(t > 0)) t = 0; // NaN -> 0
    t = std::min(t, 1.0f);
    float f = t * float(kMagma.size() - 1);
    size_t i = std::min(size_t(f), kMagma.size() - 2);
    float u = f - float(i);
    return kMagma[i] * (1.0f - u) + kMagma[i + 1] * u;
}

int textWidth(const std::string& text, int scale) {
    return text.empty() ? 0 : (int(text.size()) * kAdvance - 1) * scale;
}

void drawText(core::Image& image, int x, int y, const std::string& text, glm::vec3 color, int scale) {
    SD_CHECK(image.channels.size() == 3);
    for (size_t k = 0; k < text.size(); ++k) {
        const Glyph& g = glyphFor(text[k]);
        int gx = x + int(k) * kAdvance * scale;
        for (int row = 0; row < kGlyphH; ++row)
            for (int col = 0; col < kGlyphW; ++col)
                if (g.rows[row][col] == '#')
                    for (int sy = 0; sy < scale; ++sy)
                        for (int sx = 0; sx < scale; ++sx)
                            setPixel(image, gx + col * scale + sx, y + row * scale + sy, color);
    }
}

core::Image makeCanvas(int width, int height, glm::vec3 color) {
    core::Image im;
    im.width = width;
    im.height = height;
    im.channels = {"R", "G", "B"};
    im.linear = false;
    im.bitsPerChannel = 8;
    im.pixels.resize(size_t(width) * size_t(height) * 3);
    for (size_t i = 0; i < im.pixels.size(); i += 3) {
        im.pixels[i] = color.r;
        im.pixels[i + 1] = color.g;
        im.pixels[i + 2] = color.b;
    }
    return im;
}

core::Image heatmap(const std::vector<float>& error, int width, int height, float maxValue,
                    const std::string& label, const std::string& unit) {
    SD_CHECK(error.size() == size_t(width) * size_t(height));
    if (!(maxValue > 0)) {
        maxValue = 0;
        for (float v : error)
            if (std::isfinite(v)) maxValue = std::max(maxValue, v);
        if (maxValue <= 0) maxValue = 1; // an all-zero map: show the scale 0..1
    }
    std::array<std::string, 3> labels = {formatValue(maxValue), formatValue(maxValue / 2), "0"};
    int labelW = std::max({textWidth(labels[0]), textWidth(labels[1]), textWidth(label) - 18, textWidth(unit) - 18});
    int panelW = 10 + 14 + 4 + labelW + 8;
    int canvasH = std::max(height, kBarMinHeight);
    core::Image im = makeCanvas(width + panelW, canvasH, kPanel);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) setPixel(im, x, y, magma(error[size_t(y) * width + x] / maxValue));
    drawBar(im, width + 10, 20, 14, canvasH - 30, [](float t) { return magma(t); }, labels, label, unit);
    return im;
}

core::Image signedMap(const RgbImage& ref, const RgbImage& test, float scale, const std::string& unit) {
    size_t n = ref.pixelCount();
    std::vector<float> d(n);
    float maxAbs = 0;
    for (size_t i = 0; i < n; ++i) {
        float lr = 0.2126f * ref.r[i] + 0.7152f * ref.g[i] + 0.0722f * ref.b[i];
        float lt = 0.2126f * test.r[i] + 0.7152f * test.g[i] + 0.0722f * test.b[i];
        d[i] = lt - lr;
        if (std::isfinite(d[i])) maxAbs = std::max(maxAbs, std::fabs(d[i]));
    }
    if (!(scale > 0)) scale = maxAbs > 0 ? maxAbs : 1;
    auto colorOf = [&](float signedT) { // signedT in [-1, 1]
        float t = std::clamp(std::fabs(signedT), 0.0f, 1.0f);
        return (signedT < 0 ? kDarker : kBrighter) * std::sqrt(t); // sqrt: small errors stay visible
    };
    // Appending (not "+" + string) sidesteps a GCC 12 -Wrestrict false positive.
    std::string plus = "+", minus = "-";
    plus += formatValue(scale);
    minus += formatValue(scale);
    std::array<std::string, 3> labels = {plus, "0", minus};
    int labelW = std::max({textWidth(labels[0]), textWidth(labels[2]), textWidth("brighter") - 18, textWidth(unit) - 18});
    int panelW = 10 + 14 + 4 + labelW + 8;
    int canvasH = std::max(ref.height, kBarMinHeight);
    core::Image im = makeCanvas(ref.width + panelW, canvasH, kPanel);
    for (int y = 0; y < ref.height; ++y)
        for (int x = 0; x < ref.width; ++x) {
            float v = d[size_t(y) * ref.width + x];
            setPixel(im, x, y, colorOf(std::isfinite(v) ? v / scale : 0.0f));
        }
    // t in [0, 1] from the bottom: -scale (darker) .. 0 .. +scale (brighter)
    drawBar(im, ref.width + 10, 20, 14, canvasH - 40, [&](float t) { return colorOf(2.0f * t - 1.0f); }, labels,
            "brighter", unit);
    drawText(im, ref.width + 10, canvasH - 11, "darker", kDarker);
    return im;
}

core::Image displayImage(const RgbImage& image, bool alreadySrgb) {
    core::Image im = makeCanvas(image.width, image.height, glm::vec3(0));
    size_t n = image.pixelCount();
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
            float v = image.plane(c)[i];
            if (!std::isfinite(v)) v = 0;
            v = std::clamp(v, 0.0f, 1.0f);
            im.pixels[i * 3 + size_t(c)] = alreadySrgb ? v : core::linearToSrgb(v);
        }
    return im;
}

core::Image montage(const core::Image& refDisplay, const core::Image& testDisplay,
                    const core::Image& errorDisplay, const std::string& refLabel,
                    const std::string& testLabel, const std::string& errorLabel) {
    const core::Image* panels[3] = {&refDisplay, &testDisplay, &errorDisplay};
    const std::string* labels[3] = {&refLabel, &testLabel, &errorLabel};
    constexpr int kGap = 4, kHeader = 16;
    int width = 2 * kGap, height = 0;
    for (auto* p : panels) {
        SD_CHECK(p->channels.size() == 3);
        width += p->width;
        height = std::max(height, p->height);
    }
    core::Image im = makeCanvas(width, height + kHeader, kPanel);
    int x = 0;
    for (int i = 0; i < 3; ++i) {
        drawText(im, x + 2, 4, *labels[i], kWhite);
        blit(im, *panels[i], x, kHeader);
        x += panels[i]->width + kGap;
    }
    return im;
}

} // namespace cmp
