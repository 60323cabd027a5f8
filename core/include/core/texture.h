#pragma once
// Textures decoded once into linear float32 RGBA, and a CPU sampler with OpenGL's semantics.
// The ray caster samples Texture::texels; the rasterizer uploads the same array as GL_RGBA32F.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace core {

enum class Wrap { Repeat, MirroredRepeat, ClampToEdge, ClampToBorder };
enum class Filter { Nearest, Linear };
enum class ColorSpace { Srgb, Linear };

struct Texture {
    std::string name;           // file path as written in the scene, or "checker"
    int width = 0;              // texels
    int height = 0;             // texels
    std::vector<glm::vec4> texels; // linear RGBA, GL row order: row 0 is the BOTTOM row of the image
    Wrap wrapS = Wrap::Repeat;
    Wrap wrapT = Wrap::Repeat;
    Filter minFilter = Filter::Linear;
    Filter magFilter = Filter::Linear;
    glm::vec4 borderColor{0, 0, 0, 1};
    ColorSpace colorSpace = ColorSpace::Linear; // how the file's values were decoded (checkers: linear)

    const glm::vec4& texel(int i, int j) const { return texels[size_t(j) * size_t(width) + size_t(i)]; }
};

// Exact sRGB electro-optical transfer (IEC 61966-2-1), value in [0,1] -> linear.
float srgbToLinear(float v);
// Inverse of srgbToLinear, for 8-bit output; input clamped to [0,1].
float linearToSrgb(float v);

// Reads an image file with OpenImageIO into a Texture (rows flipped to GL order, decoded to linear
// when colorSpace is Srgb). Without colorSpace, the stored pixel format decides: 8-bit images are
// sRGB, deeper ones (16-bit, half, float) linear. Throws core::Error naming the file when it
// cannot be read.
Texture loadTextureFile(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace = std::nullopt);

// A checkerboard of squares.x by squares.y squares over a resolution.x by resolution.y image; the
// bottom-left square has colour a (texture coordinate (0,0)), neighbours alternate a/b.
Texture makeChecker(glm::ivec2 squares, glm::vec3 a, glm::vec3 b, glm::ivec2 resolution);

// Maps an integer texel coordinate through a wrap mode; returns -1 for "use the border colour".
int wrapTexelIndex(int i, int size, Wrap wrap);

// Samples one level with the given filter at texture coordinate uv (GL's s,t; texel centres at
// (i + 0.5) / size), exactly as the GL 4.5 specification, section 8.14, defines it.
glm::vec4 sampleFilter(const Texture& tex, glm::vec2 uv, Filter filter);

// Samples with GL's choice between magnification (lambda <= 0) and minification (lambda > 0).
// lambda = log2(rho), rho the texel footprint of one pixel (GL spec eq. 8.7); pass 0 when unknown
// and both filters are equal.
glm::vec4 sampleTexture(const Texture& tex, glm::vec2 uv, float lambda = 0.0f);

// GL's level of detail from the uv derivatives along screen x and y (texture coordinates per pixel).
float textureLambda(const Texture& tex, glm::vec2 duvdx, glm::vec2 duvdy);

} // namespace core
