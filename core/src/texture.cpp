#include "core/texture.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "image_module.h"
#include "texture_file.h"

namespace core {

float srgbToLinear(float v) {
    // IEC 61966-2-1: linear segment below the 0.04045 knee, 2.4 power law above it.
    if (v <= 0.04045f) return v / 12.92f;
    return std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float linearToSrgb(float v) {
    v = std::clamp(v, 0.0f, 1.0f);
    if (v <= 0.0031308f) return v * 12.92f;
    return 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

std::optional<glm::ivec2> detail::textureFileSize(const std::filesystem::path& file) {
    return imageModule(file).textureFileSize(file);
}

Texture loadTextureFile(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace) {
    return detail::imageModule(file).loadTextureFile(file, colorSpace);
}

Texture makeChecker(glm::ivec2 squares, glm::vec3 a, glm::vec3 b, glm::ivec2 resolution) {
    if (squares.x < 1 || squares.y < 1) fail("checker: squares must be at least 1 x 1");
    if (resolution.x < 1 || resolution.y < 1 || resolution.x > kMaxTextureSize ||
        resolution.y > kMaxTextureSize)
        fail("checker: resolution outside 1 .. " + std::to_string(kMaxTextureSize) + " texels per side");
    Texture tex;
    tex.name = "checker";
    tex.width = resolution.x;
    tex.height = resolution.y;
    tex.texels.resize(size_t(resolution.x) * size_t(resolution.y));
    for (int j = 0; j < resolution.y; ++j) {                // j = 0 is the bottom row (t = 0)
        const long sy = long(j) * squares.y / resolution.y; // square index, integer to avoid rounding
        for (int i = 0; i < resolution.x; ++i) {
            const long sx = long(i) * squares.x / resolution.x;
            const glm::vec3 c = ((sx + sy) % 2 == 0) ? a : b;
            tex.texels[size_t(j) * size_t(resolution.x) + size_t(i)] = glm::vec4(c, 1.0f);
        }
    }
    return tex;
}

namespace {

int imod(int a, int b) { // GL's mod: result in [0, b) also for negative a
    int m = a % b;
    return m < 0 ? m + b : m;
}

int mirror(int a) {
    return a >= 0 ? a : -(1 + a);
} // GL 4.5 eq. in table 8.20

// floor() of a float texel coordinate as an int, saturated so that huge or non-finite
// coordinates cannot overflow (they wrap or clamp like any far-away index).
int floorToInt(float u) {
    if (!(u == u)) return 0; // NaN: GL leaves it undefined; pick texel 0
    const float f = std::floor(u);
    if (f >= 1.0e9f) return 1000000000;
    if (f <= -1.0e9f) return -1000000000;
    return int(f);
}

// One level of the chain as the sampler sees it.
struct LevelRef {
    int width, height;
    const glm::vec4* texels;
};

LevelRef levelOf(const Texture& tex, int level) {
    if (level == 0) return {tex.width, tex.height, tex.texels.data()};
    SD_CHECK(level > 0 && size_t(level) <= tex.mips.size());
    const MipLevel& m = tex.mips[size_t(level - 1)];
    return {m.width, m.height, m.texels.data()};
}

glm::vec4 fetch(const Texture& tex, const LevelRef& l, int i, int j) {
    const int wi = wrapTexelIndex(i, l.width, tex.wrapS);
    const int wj = wrapTexelIndex(j, l.height, tex.wrapT);
    if (wi < 0 || wj < 0) return tex.borderColor; // a border texel (CLAMP_TO_BORDER only)
    return l.texels[size_t(wj) * size_t(l.width) + size_t(wi)];
}

// The box filter along one axis: child texel c of n covers parent texels [c * N / n, (c + 1) * N / n).
struct Taps {
    int first;
    std::vector<double> weights; // for parent texels first, first + 1, ...
};

std::vector<Taps> boxTaps(int parent, int child) {
    std::vector<Taps> taps(static_cast<size_t>(child));
    for (int c = 0; c < child; ++c) {
        // In units of 1 / child parent texels, so the ends are integers: [c * parent, (c + 1) * parent).
        const long a = long(c) * parent, b = long(c + 1) * parent;
        Taps& t = taps[size_t(c)];
        t.first = int(a / child);
        for (long k = t.first; k * child < b; ++k) {
            const long lo = std::max(a, k * child), hi = std::min(b, (k + 1) * child);
            t.weights.push_back(double(hi - lo) / double(parent));
        }
    }
    return taps;
}

glm::vec4 lerp(const glm::vec4& t0, const glm::vec4& t1, float w) {
    // The form llvmpipe uses for float textures: fma(w, t1 - t0, t0), per channel.
    const glm::vec4 d = t1 - t0;
    return {std::fma(w, d.x, t0.x), std::fma(w, d.y, t0.y), std::fma(w, d.z, t0.z), std::fma(w, d.w, t0.w)};
}

} // namespace

int wrapTexelIndex(int i, int size, Wrap wrap) {
    SD_CHECK(size > 0);
    switch (wrap) {
    case Wrap::Repeat:
        return imod(i, size);
    case Wrap::MirroredRepeat:
        return (size - 1) - mirror(imod(i, 2 * size) - size);
    case Wrap::ClampToEdge:
        return std::clamp(i, 0, size - 1);
    case Wrap::ClampToBorder:
        return (i < 0 || i >= size) ? -1 : i;
    }
    return -1;
}

bool isMipmapped(Filter f) { return f != Filter::Nearest && f != Filter::Linear; }

int mipLevelCount(int width, int height) {
    SD_CHECK(width > 0 && height > 0);
    int n = 1;
    for (int s = std::max(width, height); s > 1; s /= 2)
        ++n;
    return n;
}

glm::ivec2 mipLevelSize(int width, int height, int level) {
    SD_CHECK(level >= 0 && level < 31);
    return {std::max(1, width >> level), std::max(1, height >> level)};
}

void buildMipmaps(Texture& tex) {
    SD_CHECK(tex.width > 0 && tex.height > 0 && tex.texels.size() == size_t(tex.width) * size_t(tex.height));
    tex.mips.clear();
    const int levels = mipLevelCount(tex.width, tex.height);
    for (int d = 1; d < levels; ++d) {
        const LevelRef p = levelOf(tex, d - 1);
        const glm::ivec2 size = mipLevelSize(tex.width, tex.height, d);
        const std::vector<Taps> tx = boxTaps(p.width, size.x), ty = boxTaps(p.height, size.y);
        // Rows first (parent height x child width), then columns.
        std::vector<glm::dvec4> rows(size_t(p.height) * size_t(size.x));
        for (int j = 0; j < p.height; ++j)
            for (int i = 0; i < size.x; ++i) {
                glm::dvec4 sum(0);
                const Taps& t = tx[size_t(i)];
                for (size_t k = 0; k < t.weights.size(); ++k)
                    sum += t.weights[k] * glm::dvec4(p.texels[size_t(j) * size_t(p.width) + size_t(t.first) + k]);
                rows[size_t(j) * size_t(size.x) + size_t(i)] = sum;
            }
        MipLevel m;
        m.width = size.x;
        m.height = size.y;
        m.texels.resize(size_t(size.x) * size_t(size.y));
        for (int j = 0; j < size.y; ++j)
            for (int i = 0; i < size.x; ++i) {
                glm::dvec4 sum(0);
                const Taps& t = ty[size_t(j)];
                for (size_t k = 0; k < t.weights.size(); ++k)
                    sum += t.weights[k] * rows[(size_t(t.first) + k) * size_t(size.x) + size_t(i)];
                m.texels[size_t(j) * size_t(size.x) + size_t(i)] = glm::vec4(sum);
            }
        tex.mips.push_back(std::move(m));
    }
}

glm::vec4 sampleFilter(const Texture& tex, glm::vec2 uv, Filter filter, int level) {
    SD_CHECK(tex.width > 0 && tex.height > 0 && tex.texels.size() == size_t(tex.width) * size_t(tex.height));
    SD_CHECK(!isMipmapped(filter));
    const LevelRef l = levelOf(tex, level);
    const float u = uv.x * float(l.width); // texel space
    const float v = uv.y * float(l.height);
    if (filter == Filter::Nearest) return fetch(tex, l, floorToInt(u), floorToInt(v));
    // GL 4.5 eq. 8.10-8.12: i0 = floor(u - 1/2), i1 = i0 + 1, alpha = frac(u - 1/2).
    const float us = u - 0.5f, vs = v - 0.5f;
    const float fu = std::floor(us), fv = std::floor(vs);
    const int i0 = floorToInt(us), j0 = floorToInt(vs);
    // frac() of an infinite or NaN coordinate is NaN; GL leaves those undefined, we take weight 0
    // so that a bad uv gives a texel rather than a NaN colour.
    const float alpha = std::isfinite(us) ? us - fu : 0.0f;
    const float beta = std::isfinite(vs) ? vs - fv : 0.0f;
    const glm::vec4 bottom = lerp(fetch(tex, l, i0, j0), fetch(tex, l, i0 + 1, j0), alpha);
    const glm::vec4 top = lerp(fetch(tex, l, i0, j0 + 1), fetch(tex, l, i0 + 1, j0 + 1), alpha);
    return lerp(bottom, top, beta);
}

glm::vec4 sampleTexture(const Texture& tex, glm::vec2 uv, float lambda) {
    // GL's switch-over point between magnification and minification is lambda = 0.
    if (!(lambda > 0.0f)) return sampleFilter(tex, uv, tex.magFilter);
    if (!isMipmapped(tex.minFilter)) return sampleFilter(tex, uv, tex.minFilter);
    const int q = mipLevelCount(tex.width, tex.height) - 1; // base level 0, max level q
    SD_CHECK(tex.mips.size() == size_t(q)); // buildMipmaps ran
    const bool linearInLevel = tex.minFilter == Filter::LinearMipmapNearest || tex.minFilter == Filter::LinearMipmapLinear;
    const Filter within = linearInLevel ? Filter::Linear : Filter::Nearest;
    if (tex.minFilter == Filter::NearestMipmapNearest || tex.minFilter == Filter::LinearMipmapNearest) {
        // GL 4.5 eq. 8.15: d = 0 for lambda <= 1/2, else ceil(lambda + 1/2) - 1, at most q.
        const int d = lambda <= 0.5f ? 0 : int(std::min(float(q), std::ceil(lambda + 0.5f) - 1.0f));
        return sampleFilter(tex, uv, within, d);
    }
    // GL 4.5 eq. 8.16-8.17: levels floor(lambda) and the next, weight frac(lambda); both q beyond q.
    if (lambda >= float(q)) return sampleFilter(tex, uv, within, q);
    const int d1 = int(std::floor(lambda));
    return lerp(sampleFilter(tex, uv, within, d1), sampleFilter(tex, uv, within, d1 + 1), lambda - float(d1));
}

glm::vec4 sampleTextureGrad(const Texture& tex, glm::vec2 uv, glm::vec2 duvdx, glm::vec2 duvdy) {
    const glm::vec2 size(float(tex.width), float(tex.height));
    const float px = glm::length(duvdx * size), py = glm::length(duvdy * size); // texels per pixel
    const float pmax = std::max(px, py), pmin = std::min(px, py);
    if (!(tex.maxAnisotropy > 1.0f) || !(pmin > 0.0f) || !(pmax > pmin) || !std::isfinite(pmax))
        return sampleTexture(tex, uv, textureLambda(tex, duvdx, duvdy));
    const int n = int(std::min(std::ceil(pmax / pmin), std::floor(tex.maxAnisotropy)));
    const float lambda = std::clamp(std::log2(pmax / float(n)), -1000.0f, 1000.0f);
    const glm::vec2 axis = px >= py ? duvdx : duvdy;
    glm::vec4 sum(0);
    for (int i = 1; i <= n; ++i)
        sum += sampleTexture(tex, uv + axis * (-0.5f + float(i) / float(n + 1)), lambda);
    return sum / float(n);
}

float textureRho(const Texture& tex, glm::vec2 duvdx, glm::vec2 duvdy) {
    const float w = float(tex.width), h = float(tex.height);
    // GL 4.5 eq. 8.7 with u = s * w, v = t * h.
    const float rx = std::sqrt(duvdx.x * w * duvdx.x * w + duvdx.y * h * duvdx.y * h);
    const float ry = std::sqrt(duvdy.x * w * duvdy.x * w + duvdy.y * h * duvdy.y * h);
    return std::max(rx, ry);
}

std::vector<float> texelFootprint(const Texture& tex, const std::vector<glm::vec2>& uv, int width, int height) {
    std::vector<float> rho(size_t(width) * size_t(height), 0.0f);
    for (int y = 0; y + 1 < height; ++y)
        for (int x = 0; x + 1 < width; ++x) {
            const size_t i = size_t(y) * size_t(width) + size_t(x);
            rho[i] = textureRho(tex, uv[i + 1] - uv[i], uv[i + size_t(width)] - uv[i]);
        }
    return rho;
}

float textureLambda(const Texture& tex, glm::vec2 duvdx, glm::vec2 duvdy) {
    const float rho = textureRho(tex, duvdx, duvdy);
    // lambda is clamped to [TEXTURE_MIN_LOD, TEXTURE_MAX_LOD] = [-1000, 1000] by default.
    if (!(rho > 0.0f)) return -1000.0f; // no footprint (or NaN): magnification
    return std::clamp(std::log2(rho), -1000.0f, 1000.0f);
}

} // namespace core
