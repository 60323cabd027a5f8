#pragma once
// Textures decoded once into linear float32 RGBA with their mip chain, and a CPU sampler with
// OpenGL's semantics. The ray caster samples Texture::texels and Texture::mips; the rasterizer
// uploads the same arrays, level by level, as GL_RGBA32F.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/enum_names.h"

namespace core {

enum class Wrap { Repeat, MirroredRepeat, ClampToEdge, ClampToBorder };
// Nearest and Linear serve as magnification and minification filters; the four mipmapped ones
// (GL's NEAREST_MIPMAP_NEAREST ... LINEAR_MIPMAP_LINEAR: within-level filter, then between-level
// choice) are minification filters only.
enum class Filter { Nearest, Linear, NearestMipmapNearest, LinearMipmapNearest, NearestMipmapLinear, LinearMipmapLinear };
// The scene format's names (docs/scene-format.md). The two magnification filters come first.
inline constexpr EnumName<Wrap> kWrapNames[] = {{Wrap::Repeat, "repeat"},
                                                {Wrap::MirroredRepeat, "mirrored_repeat"},
                                                {Wrap::ClampToEdge, "clamp_to_edge"},
                                                {Wrap::ClampToBorder, "clamp_to_border"}};
inline constexpr EnumName<Filter> kFilterNames[] = {{Filter::Nearest, "nearest"},
                                                    {Filter::Linear, "linear"},
                                                    {Filter::NearestMipmapNearest, "nearest_mipmap_nearest"},
                                                    {Filter::LinearMipmapNearest, "linear_mipmap_nearest"},
                                                    {Filter::NearestMipmapLinear, "nearest_mipmap_linear"},
                                                    {Filter::LinearMipmapLinear, "linear_mipmap_linear"}};
inline constexpr std::size_t kMagnificationFilterCount = 2; // the first two of kFilterNames
enum class ColorSpace { Srgb, Linear };

// One level of a mip chain below level 0: GL row order like Texture::texels.
struct MipLevel {
    int width = 0;
    int height = 0;
    std::vector<glm::vec4> texels;
};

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
    float maxAnisotropy = 1.0f;                 // GL_TEXTURE_MAX_ANISOTROPY, 1 .. 16 (1: isotropic)
    std::vector<MipLevel> mips;                 // levels 1 .. q (buildMipmaps); empty unless mipmapped

    const glm::vec4& texel(int i, int j) const { return texels[size_t(j) * size_t(width) + size_t(i)]; }
};

// Exact sRGB electro-optical transfer (IEC 61966-2-1), value in [0,1] -> linear.
float srgbToLinear(float v);
// Inverse of srgbToLinear, for 8-bit output; input clamped to [0,1]. The one sRGB encode: the
// transfer function is defined on [0,1], every caller writes display codes that must lie there, and
// clamping here means no caller can forget it (compare had an unclamped copy whose one caller
// clamped first; a value outside [0,1] would encode to a code outside 0 .. 255).
float linearToSrgb(float v);

// Reads an image file with OpenImageIO into a Texture (rows flipped to GL order, decoded to linear
// when colorSpace is Srgb). Without colorSpace, the stored pixel format decides: 8-bit images are
// sRGB, deeper ones (16-bit, half, float) linear. Throws core::Error naming the file when it
// cannot be read.
Texture loadTextureFile(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace = std::nullopt);

// A checkerboard of squares.x by squares.y squares over a resolution.x by resolution.y image; the
// bottom-left square has colour a (texture coordinate (0,0)), neighbours alternate a/b.
Texture makeChecker(glm::ivec2 squares, glm::vec3 a, glm::vec3 b, glm::ivec2 resolution);

// True for the four *_MIPMAP_* filters.
bool isMipmapped(Filter f);
// The scene format's names, from kWrapNames and kFilterNames.
inline const char* wrapName(Wrap w) { return nameOf(kWrapNames, w); }
inline const char* filterName(Filter f) { return nameOf(kFilterNames, f); }

// The number of levels of a full chain: 1 + floor(log2(max(width, height))) (GL 4.5 eq. 8.6).
int mipLevelCount(int width, int height);
// Level d's size as GL defines it for any texture, power of two or not: max(1, floor(size / 2^d)).
glm::ivec2 mipLevelSize(int width, int height, int level);

// Builds levels 1 .. q of the chain from level 0, each from the one above by a box filter: a child
// texel is the area-weighted mean, in linear float (sums in double), of the parent texels its
// footprint covers when both levels span the same [0, 1] square. A parent side of 2n texels gives
// plain 2-texel averages; an odd side 2n+1 -> n gives each child 2 + 1/n parent texels, split
// texels weighted by the part inside. Every level keeps level 0's mean.
void buildMipmaps(Texture& tex);

// Maps an integer texel coordinate through a wrap mode; returns -1 for "use the border colour".
int wrapTexelIndex(int i, int size, Wrap wrap);

// Samples one level with the given filter at texture coordinate uv (GL's s,t; texel centres at
// (i + 0.5) / size), exactly as the GL 4.5 specification, section 8.14, defines it.
// filter is Nearest or Linear; level indexes the mip chain (0 = texels).
glm::vec4 sampleFilter(const Texture& tex, glm::vec2 uv, Filter filter, int level = 0);

// Samples with GL's choice between magnification (lambda <= 0) and minification (lambda > 0),
// and for a mipmapped minification filter GL's level selection (GL 4.5 section 8.14.3: nearest
// level d = ceil(lambda + 1/2) - 1, or levels floor(lambda) and floor(lambda) + 1 blended by
// frac(lambda), clamped to the last level q). lambda = log2(rho), rho the texel footprint of one
// pixel (GL spec eq. 8.7); pass 0 when unknown and both filters are equal.
glm::vec4 sampleTexture(const Texture& tex, glm::vec2 uv, float lambda = 0.0f);

// The full sampler for one fragment from its uv derivatives along screen x and y (texture
// coordinates per pixel): lambda by textureLambda, and with maxAnisotropy > 1 the example rule of
// GL_EXT_texture_filter_anisotropic (N = min(ceil(Pmax / Pmin), maxAnisotropy) samples spread
// along the major axis at offsets -1/2 + i / (N + 1), i = 1 .. N, each at lambda = log2(Pmax / N)).
glm::vec4 sampleTextureGrad(const Texture& tex, glm::vec2 uv, glm::vec2 duvdx, glm::vec2 duvdy);

// GL's scale factor rho (GL 4.5 eq. 8.7): texels per pixel along the longer of the two screen axes.
float textureRho(const Texture& tex, glm::vec2 duvdx, glm::vec2 duvdy);
// GL's level of detail from the uv derivatives along screen x and y (texture coordinates per pixel).
float textureLambda(const Texture& tex, glm::vec2 duvdx, glm::vec2 duvdy);
// rho of every pixel of a uv image (width x height, row 0 at the top, uvs at pixel centres) from the
// forward differences to the right and lower neighbours; 0 in the last column and row, where there
// is no neighbour. The footprint the bench's texture suite and the mipmap tests sort pixels by.
std::vector<float> texelFootprint(const Texture& tex, const std::vector<glm::vec2>& uv, int width, int height);

} // namespace core
