// The CPU sampler against the GL 4.5 formulas (section 8.14), written out again here independently:
// wrap modes in texture-coordinate form where GL 3.x states them that way, weights in double.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "core/texture.h"
#include "test_support.h"

namespace fs = std::filesystem;
using core::Filter;
using core::Texture;
using core::Wrap;

namespace {

// A texture whose every texel is different, so any wrong index shows up.
Texture makeNumbered(int w, int h) {
    Texture t;
    t.name = "numbered";
    t.width = w;
    t.height = h;
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i)
            t.texels.push_back(
                glm::vec4(float(i) / 8, float(j) / 8, float(i + w * j) / 32, 0.25f + 0.01f * float(i)));
    t.borderColor = glm::vec4(0.9f, 0.1f, 0.7f, 0.3f);
    return t;
}

double srgbReference(double v) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

// Texel index of a GL integer coordinate, as table 8.20 defines it, in a second formulation.
// Returns -1 for a border texel.
int wrapReference(long i, int size, Wrap wrap) {
    switch (wrap) {
    case Wrap::Repeat:
        return int(((i % size) + size) % size);
    case Wrap::MirroredRepeat: {
        long period = 2L * size;
        long m = ((i % period) + period) % period; // position in one forward+backward period
        return int(m < size ? m : period - 1 - m);
    }
    case Wrap::ClampToEdge:
        return int(std::min<long>(std::max<long>(i, 0), size - 1));
    case Wrap::ClampToBorder:
        return (i < 0 || i >= size) ? -1 : int(i);
    }
    return -1;
}

// Texel (a, b) of level 0, the border colour where either index is -1 (a border texel).
glm::dvec4 texelOrBorder(const Texture& t, int a, int b) {
    if (a < 0 || b < 0) return glm::dvec4(t.borderColor);
    return glm::dvec4(t.texels[size_t(b) * size_t(t.width) + size_t(a)]);
}

glm::dvec4 texelReference(const Texture& t, long i, long j) {
    return texelOrBorder(t, wrapReference(i, t.width, t.wrapS), wrapReference(j, t.height, t.wrapT));
}

// Nearest in texture-coordinate form (GL 3.x wording): repeat uses frac(s), mirrored repeat
// reflects s on odd periods, clamp modes clamp the index.
int nearestIndexReference(double s, int size, Wrap wrap) {
    switch (wrap) {
    case Wrap::Repeat:
        return std::min(int(std::floor((s - std::floor(s)) * size)), size - 1);
    case Wrap::MirroredRepeat: {
        double fl = std::floor(s);
        double f = s - fl;
        bool odd = std::fmod(std::fabs(fl), 2.0) == 1.0;
        double m = odd ? 1.0 - f : f;
        return std::min(int(std::floor(m * size)), size - 1);
    }
    case Wrap::ClampToEdge:
        return std::clamp(int(std::floor(s * size)), 0, size - 1);
    case Wrap::ClampToBorder: {
        double u = std::floor(s * size);
        return (u < 0 || u >= size) ? -1 : int(u);
    }
    }
    return -1;
}

glm::dvec4 nearestReference(const Texture& t, double s, double tc) {
    return texelOrBorder(t, nearestIndexReference(s, t.width, t.wrapS), nearestIndexReference(tc, t.height, t.wrapT));
}

// GL 4.5 eq. 8.11: the bilinear sum with weights (1-a)(1-b), a(1-b), (1-a)b, ab.
glm::dvec4 linearReference(const Texture& t, double s, double tc) {
    double u = s * t.width - 0.5, v = tc * t.height - 0.5;
    long i0 = long(std::floor(u)), j0 = long(std::floor(v));
    double a = u - std::floor(u), b = v - std::floor(v);
    return (1 - a) * (1 - b) * texelReference(t, i0, j0) + a * (1 - b) * texelReference(t, i0 + 1, j0) +
           (1 - a) * b * texelReference(t, i0, j0 + 1) + a * b * texelReference(t, i0 + 1, j0 + 1);
}

const Wrap kWraps[] = {Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge, Wrap::ClampToBorder};
// Below 0, inside, above 1; none of them lands on a texel boundary of a 4 x 3 texture (a tie
// there is implementation-defined).
const double kCoords[] = {-2.2, -1.3, -0.61, -0.07, 0.13, 0.49, 0.77, 0.95, 1.01, 1.49, 1.7, 2.7};

void expectNear(const glm::vec4& got, const glm::dvec4& want, double tol, const std::string& what) {
    for (int c = 0; c < 4; ++c)
        EXPECT_NEAR(got[c], want[c], tol) << what << " channel " << c;
}

} // namespace

TEST(Srgb, ExactFormulaAtKnownValues) {
    // 128/255 is the classic mid-grey: 0.2158605 linear.
    EXPECT_NEAR(core::srgbToLinear(128.0f / 255.0f), 0.2158605, 1e-6);
    EXPECT_NEAR(core::srgbToLinear(128.0f / 255.0f), srgbReference(128.0 / 255.0), 1e-6);
    EXPECT_NEAR(core::srgbToLinear(10.0f / 255.0f), 10.0 / 255.0 / 12.92, 1e-8); // linear segment
    EXPECT_EQ(core::srgbToLinear(0.0f), 0.0f);
    EXPECT_NEAR(core::srgbToLinear(1.0f), 1.0, 1e-6);
    for (int k = 0; k <= 255; ++k) {
        double v = k / 255.0;
        EXPECT_NEAR(core::srgbToLinear(float(v)), srgbReference(v), 1e-6) << k;
        EXPECT_NEAR(core::linearToSrgb(core::srgbToLinear(float(v))), v, 2e-6) << k;
    }
    EXPECT_EQ(core::linearToSrgb(-0.5f), 0.0f); // clamped
    EXPECT_NEAR(core::linearToSrgb(7.0f), 1.0f, 1e-6);
}

TEST(WrapTexelIndex, TableOfGlSpec) {
    for (Wrap w : kWraps)
        for (int size : {1, 2, 3, 4, 7})
            for (long i = -20; i <= 20; ++i)
                EXPECT_EQ(core::wrapTexelIndex(int(i), size, w), wrapReference(i, size, w))
                    << wrapName(w) << " size " << size << " i " << i;
    // Hand-checked rows of a 4-texel axis.
    EXPECT_EQ(core::wrapTexelIndex(-1, 4, Wrap::MirroredRepeat), 0);
    EXPECT_EQ(core::wrapTexelIndex(4, 4, Wrap::MirroredRepeat), 3);
    EXPECT_EQ(core::wrapTexelIndex(8, 4, Wrap::MirroredRepeat), 0);
    EXPECT_EQ(core::wrapTexelIndex(-5, 4, Wrap::Repeat), 3);
    EXPECT_EQ(core::wrapTexelIndex(-5, 4, Wrap::ClampToEdge), 0);
    EXPECT_EQ(core::wrapTexelIndex(4, 4, Wrap::ClampToBorder), -1);
    EXPECT_EQ(core::wrapTexelIndex(-1, 4, Wrap::ClampToBorder), -1);
}

// sampleFilter(filter) on the numbered 4 x 3 texture against reference(t, s, tc) within `tolerance`, for
// every pair of wrap modes and every pair of kCoords.
template <class Reference> void expectEveryWrapCombination(Filter filter, Reference reference, double tolerance) {
    Texture t = makeNumbered(4, 3);
    for (Wrap ws : kWraps)
        for (Wrap wt : kWraps) {
            t.wrapS = ws;
            t.wrapT = wt;
            for (double s : kCoords)
                for (double tc : kCoords) {
                    glm::vec4 got = core::sampleFilter(t, glm::vec2(float(s), float(tc)), filter);
                    expectNear(got, reference(t, s, tc), tolerance,
                               std::string(wrapName(ws)) + "/" + wrapName(wt) + " at " + std::to_string(s) +
                                   "," + std::to_string(tc));
                }
        }
}

TEST(SampleFilter, NearestEveryWrapCombination) {
    expectEveryWrapCombination(Filter::Nearest, nearestReference, 0.0);
}

TEST(SampleFilter, LinearEveryWrapCombination) {
    // float32 coordinates and lerps against a double bilinear sum.
    expectEveryWrapCombination(
        Filter::Linear,
        [](const Texture& t, double s, double tc) { return linearReference(t, double(float(s)), double(float(tc))); },
        2e-6);
}

TEST(SampleFilter, HandCheckedValues) {
    Texture t = makeNumbered(4, 3);
    // Texel centres return the texel exactly, for both filters.
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 4; ++i) {
            glm::vec2 c((i + 0.5f) / 4, (j + 0.5f) / 3);
            EXPECT_EQ(core::sampleFilter(t, c, Filter::Nearest), t.texel(i, j));
            glm::vec4 l = core::sampleFilter(t, c, Filter::Linear);
            for (int k = 0; k < 4; ++k)
                EXPECT_NEAR(l[k], t.texel(i, j)[k], 1e-6);
        }
    // Halfway between texels (0,0) and (1,0) on the bottom row: their mean.
    glm::vec4 mid = core::sampleFilter(t, glm::vec2(0.25f, 0.5f / 3), Filter::Linear);
    EXPECT_NEAR(mid.x, (t.texel(0, 0).x + t.texel(1, 0).x) / 2, 1e-6);
    // Repeat at the left edge (u = 0) blends the last and first column half and half.
    t.wrapS = Wrap::Repeat;
    glm::vec4 seam = core::sampleFilter(t, glm::vec2(0.0f, 0.5f / 3), Filter::Linear);
    EXPECT_NEAR(seam.x, (t.texel(3, 0).x + t.texel(0, 0).x) / 2, 1e-6);
    // Clamp to border at u = 0 blends half border colour in; far outside it is the border colour.
    t.wrapS = Wrap::ClampToBorder;
    t.wrapT = Wrap::ClampToBorder;
    glm::vec4 edge = core::sampleFilter(t, glm::vec2(0.0f, 0.5f / 3), Filter::Linear);
    EXPECT_NEAR(edge.x, (t.borderColor.x + t.texel(0, 0).x) / 2, 1e-6);
    EXPECT_NEAR(edge.w, (t.borderColor.w + t.texel(0, 0).w) / 2, 1e-6);
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(-1.3f, 2.7f), Filter::Linear), t.borderColor);
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(-1.3f, 0.5f), Filter::Nearest), t.borderColor);
    // Clamp to edge far outside: the corner texel.
    t.wrapS = Wrap::ClampToEdge;
    t.wrapT = Wrap::ClampToEdge;
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(2.7f, -1.3f), Filter::Linear), t.texel(3, 0));
    // Mirrored repeat: s = 1.2 mirrors to 0.8, i.e. texel floor(0.8 * 4) = 3; s = -0.1 -> 0.1 -> 0.
    t.wrapS = Wrap::MirroredRepeat;
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(1.2f, 0.5f), Filter::Nearest), t.texel(3, 1));
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(-0.1f, 0.5f), Filter::Nearest), t.texel(0, 1));
    EXPECT_EQ(core::sampleFilter(t, glm::vec2(1.9f, 0.5f), Filter::Nearest), t.texel(0, 1));
}

TEST(TextureLambda, GlEquation87) {
    Texture t = makeNumbered(64, 32);
    t.texels.assign(64 * 32, glm::vec4(0));
    // rho = max(|(du/dx W, dv/dx H)|, |(du/dy W, dv/dy H)|).
    EXPECT_NEAR(core::textureLambda(t, {1.0f / 32, 0}, {0, 0}), 1.0, 1e-6);           // rho = 2
    EXPECT_NEAR(core::textureLambda(t, {1.0f / 128, 0}, {0, 1.0f / 64}), -1.0, 1e-6); // rho = 0.5
    EXPECT_NEAR(core::textureLambda(t, {0, 0}, {0, 1.0f / 8}), 2.0, 1e-6);            // dv/dy * H = 4
    EXPECT_NEAR(core::textureLambda(t, {3.0f / 64, 4.0f / 32}, {0, 0}), std::log2(5.0), 1e-6); // |(3,4)| = 5
    EXPECT_NEAR(core::textureLambda(t, {1.0f / 64, 0}, {0, 1.0f / 32}), 0.0, 1e-6); // one texel per pixel
    EXPECT_LE(core::textureLambda(t, {0, 0}, {0, 0}), 0.0f);                        // no footprint: magnified
}

TEST(SampleTexture, LambdaPicksMinOrMag) {
    Texture t = makeNumbered(4, 3);
    t.minFilter = Filter::Nearest;
    t.magFilter = Filter::Linear;
    glm::vec2 uv(0.3f, 0.4f); // not a texel centre, so the two filters differ
    glm::vec4 nearest = core::sampleFilter(t, uv, Filter::Nearest);
    glm::vec4 linear = core::sampleFilter(t, uv, Filter::Linear);
    ASSERT_NE(nearest, linear);
    EXPECT_EQ(core::sampleTexture(t, uv, 0.5f), nearest); // minified
    EXPECT_EQ(core::sampleTexture(t, uv, 0.0f), linear);  // lambda = 0 is magnification
    EXPECT_EQ(core::sampleTexture(t, uv, -3.0f), linear);
    t.minFilter = Filter::Linear;
    t.magFilter = Filter::Nearest;
    EXPECT_EQ(core::sampleTexture(t, uv, 1e-4f), linear);
    EXPECT_EQ(core::sampleTexture(t, uv, 0.0f), nearest);
}

TEST(MakeChecker, SquaresAndOrientation) {
    glm::vec3 a(1, 0.5f, 0.25f), b(0.1f, 0.2f, 0.3f);
    Texture t = core::makeChecker({2, 2}, a, b, {4, 4});
    ASSERT_EQ(t.width, 4);
    ASSERT_EQ(t.height, 4);
    EXPECT_EQ(t.texel(0, 0), glm::vec4(a, 1)); // bottom-left square is a
    EXPECT_EQ(t.texel(1, 1), glm::vec4(a, 1));
    EXPECT_EQ(t.texel(2, 0), glm::vec4(b, 1));
    EXPECT_EQ(t.texel(0, 3), glm::vec4(b, 1));
    EXPECT_EQ(t.texel(3, 3), glm::vec4(a, 1));
    // uv (0,0) samples a; 8x8 squares alternate along a row.
    Texture big = core::makeChecker({8, 8}, a, b, {256, 256});
    EXPECT_EQ(core::sampleFilter(big, {0.01f, 0.01f}, Filter::Nearest), glm::vec4(a, 1));
    EXPECT_EQ(core::sampleFilter(big, {0.01f + 1.0f / 8, 0.01f}, Filter::Nearest), glm::vec4(b, 1));
    EXPECT_THROW(core::makeChecker({0, 2}, a, b, {4, 4}), core::Error);
    EXPECT_THROW(core::makeChecker({2, 2}, a, b, {core::kMaxTextureSize + 1, 4}), core::Error);
}

TEST(LoadTextureFile, RowsFlippedAndSrgbDecoded) {
    testutil::TempDir dir("texture-load");
    // A 2 x 2 RGBA PNG as stored: top row (file row 0) then bottom row.
    core::Image img = testutil::image(2, 2, {"R", "G", "B", "A"},
                                      {128 / 255.f, 0, 0, 1, 0, 128 / 255.f, 0, 128 / 255.f, // top: red-ish, green-ish
                                       0,           0, 1, 1, 1, 1,           1, 0});         // bottom: blue, white
    core::writeImage(img, dir / "t.png");
    Texture s = core::loadTextureFile(dir / "t.png", core::ColorSpace::Srgb);
    ASSERT_EQ(s.width, 2);
    ASSERT_EQ(s.height, 2);
    EXPECT_EQ(s.texel(0, 0), glm::vec4(0, 0, 1, 1)); // GL row 0 = bottom row of the picture
    EXPECT_EQ(s.texel(1, 0), glm::vec4(1, 1, 1, 0));
    EXPECT_NEAR(s.texel(0, 1).r, 0.2158605, 1e-6); // sRGB decoded
    EXPECT_NEAR(s.texel(1, 1).g, 0.2158605, 1e-6);
    EXPECT_NEAR(s.texel(1, 1).a, 128 / 255.0, 1e-6); // alpha is never decoded
    Texture l = core::loadTextureFile(dir / "t.png", core::ColorSpace::Linear);
    EXPECT_NEAR(l.texel(0, 1).r, 128 / 255.0, 1e-6);
    // uv (0.25, 0.75) is the top-left texel as a person sees the picture.
    EXPECT_NEAR(core::sampleFilter(s, {0.25f, 0.75f}, Filter::Nearest).r, 0.2158605, 1e-6);
}

TEST(LoadTextureFile, GreyAndGreyAlphaChannels) {
    testutil::TempDir dir("texture-grey");
    core::Image g = testutil::image(1, 1, {"Y"}, {128 / 255.f});
    core::writeImage(g, dir / "g.png");
    Texture t = core::loadTextureFile(dir / "g.png", core::ColorSpace::Srgb);
    EXPECT_NEAR(t.texel(0, 0).r, 0.2158605, 1e-6);
    EXPECT_EQ(t.texel(0, 0).r, t.texel(0, 0).g);
    EXPECT_EQ(t.texel(0, 0).r, t.texel(0, 0).b);
    EXPECT_EQ(t.texel(0, 0).a, 1.0f);
    g.channels = {"Y", "A"};
    g.pixels = {1.0f, 64 / 255.f};
    core::writeImage(g, dir / "ga.png");
    t = core::loadTextureFile(dir / "ga.png", core::ColorSpace::Srgb);
    EXPECT_NEAR(t.texel(0, 0).g, 1.0, 1e-6);
    EXPECT_NEAR(t.texel(0, 0).a, 64 / 255.0, 1e-6);
    // A float EXR with colorspace linear is taken as stored.
    core::Image e = testutil::image(1, 1, {"R", "G", "B"}, {2.5f, -0.25f, 0.125f});
    core::writeImage(e, dir / "e.exr");
    t = core::loadTextureFile(dir / "e.exr", core::ColorSpace::Linear);
    EXPECT_EQ(t.texel(0, 0), glm::vec4(2.5f, -0.25f, 0.125f, 1.0f));
}

// A one-pixel binary PGM (P5), written byte by byte: maxval 255 stores 8 bits, 65535 stores 16 bits
// big-endian (Netpbm), so the test controls the bit depth without an image library.
void writePgm(const fs::path& file, unsigned maxval, unsigned value) {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    ASSERT_NE(f, nullptr) << file;
    std::fprintf(f, "P5\n1 1\n%u\n", maxval);
    if (maxval > 255) {
        std::fputc(int(value >> 8), f);
        std::fputc(int(value & 0xff), f);
    } else {
        std::fputc(int(value), f);
    }
    std::fclose(f);
}

// Without "colorspace", the stored pixel format decides (spec: srgb is the default for 8-bit
// images): 8-bit files are sRGB-decoded, 16-bit and float files taken as stored, whatever their
// extension (a float TIFF was decoded as sRGB when the extension decided).
TEST(LoadTextureFile, DefaultColorSpaceFollowsThePixelFormat) {
    testutil::TempDir dir("texture-colorspace");
    const double kMidSrgb = 0.2158605; // srgbToLinear(128 / 255)
    core::Image grey = testutil::image(1, 1, {"Y"}, {128 / 255.f});
    core::writeImage(grey, dir / "g8.png"); // 8 bits per channel
    grey.pixels = {0.5f};
    core::writeImage(grey, dir / "f32.tif"); // float32 (writeImage's TIFFs are float)
    writePgm(dir / "g8.pgm", 255, 128);
    writePgm(dir / "g16.pgm", 65535, 32768);

    Texture t = core::loadTextureFile(dir / "g8.png");
    EXPECT_EQ(t.colorSpace, core::ColorSpace::Srgb);
    EXPECT_NEAR(t.texel(0, 0).r, kMidSrgb, 1e-6);
    t = core::loadTextureFile(dir / "g8.pgm");
    EXPECT_EQ(t.colorSpace, core::ColorSpace::Srgb);
    EXPECT_NEAR(t.texel(0, 0).r, kMidSrgb, 1e-6);
    t = core::loadTextureFile(dir / "g16.pgm");
    EXPECT_EQ(t.colorSpace, core::ColorSpace::Linear);
    EXPECT_NEAR(t.texel(0, 0).r, 32768 / 65535.0, 1e-6);
    t = core::loadTextureFile(dir / "f32.tif");
    EXPECT_EQ(t.colorSpace, core::ColorSpace::Linear);
    EXPECT_EQ(t.texel(0, 0).r, 0.5f);

    // The scene loader: no key = by format, an explicit "colorspace" overrides it either way.
    const std::string sceneText = R"({ "materials": {
        "a": { "texture": { "file": "f32.tif" } },
        "b": { "texture": { "file": "f32.tif", "colorspace": "srgb" } },
        "c": { "texture": { "file": "g8.png" } },
        "d": { "texture": { "file": "g8.png", "colorspace": "linear" } },
        "e": { "texture": { "file": "g16.pgm" } } } })";
    {
        std::FILE* f = std::fopen((dir / "s.json").c_str(), "wb");
        ASSERT_NE(f, nullptr);
        std::fputs(sceneText.c_str(), f);
        std::fclose(f);
    }
    core::Scene scene = core::loadScene(dir / "s.json");
    ASSERT_EQ(scene.textures.size(), 5u);
    EXPECT_EQ(scene.textures[0].texel(0, 0).r, 0.5f);
    EXPECT_NEAR(scene.textures[1].texel(0, 0).r, core::srgbToLinear(0.5f), 1e-7); // 0.2140411
    EXPECT_NEAR(scene.textures[2].texel(0, 0).r, kMidSrgb, 1e-6);
    EXPECT_NEAR(scene.textures[3].texel(0, 0).r, 128 / 255.0, 1e-6);
    EXPECT_NEAR(scene.textures[4].texel(0, 0).r, 32768 / 65535.0, 1e-6);
    // Every file read is listed, so outputs can be refused when they would overwrite one.
    auto listed = [&](const fs::path& p) {
        for (const fs::path& in : scene.inputs)
            if (fs::equivalent(in, p)) return true;
        return false;
    };
    EXPECT_TRUE(listed(dir / "s.json"));
    EXPECT_TRUE(listed(dir / "f32.tif"));
    EXPECT_TRUE(listed(dir / "g8.png"));
    EXPECT_TRUE(listed(dir / "g16.pgm"));
}

TEST(LoadTextureFile, ErrorsNameTheFile) {
    testutil::TempDir dir("texture-err");
    fs::path missing = dir / "missing.png";
    try {
        core::loadTextureFile(missing, core::ColorSpace::Srgb);
        FAIL() << "no error for a missing texture";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
    }
    fs::path garbage = dir / "garbage.png";
    {
        FILE* f = std::fopen(garbage.c_str(), "wb");
        std::fputs("this is not a png", f);
        std::fclose(f);
    }
    testing::internal::CaptureStderr();
    try {
        core::loadTextureFile(garbage, core::ColorSpace::Srgb);
        ADD_FAILURE() << "no error for a garbage texture";
    } catch (const core::Error& e) {
        std::string what = e.what();
        EXPECT_NE(what.find(garbage.string()), std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), ""); // OIIO must not print on its own
    // Over the size limit: refused from the header (a 16385 x 1 PNG is tiny on disk).
    core::Image wide = testutil::image(core::kMaxTextureSize + 1, 1, {"Y"}, {}, 0.5f);
    core::writeImage(wide, dir / "wide.png");
    try {
        core::loadTextureFile(dir / "wide.png", core::ColorSpace::Srgb);
        FAIL() << "no error for an oversized texture";
    } catch (const core::Error& e) {
        std::string what = e.what();
        EXPECT_NE(what.find("wide.png"), std::string::npos) << what;
        EXPECT_NE(what.find(std::to_string(core::kMaxTextureSize)), std::string::npos) << what;
    }
}

TEST(LoadTextureFile, LargeImageReadInBandsKeepsEveryRow) {
    // 1024 x 1100 RGBA floats is more than one read band (4M floats): rows must still land in
    // their flipped place.
    testutil::TempDir dir("texture-bands");
    core::Image img;
    img.width = 1024;
    img.height = 1100;
    img.channels = {"R", "G", "B", "A"};
    img.pixels.resize(size_t(img.width) * img.height * 4);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            float* p = &img.pixels[(size_t(y) * img.width + x) * 4];
            p[0] = float(y);
            p[1] = float(x);
            p[2] = 0.5f;
            p[3] = 1.0f;
        }
    core::writeImage(img, dir / "big.exr");
    Texture t = core::loadTextureFile(dir / "big.exr", core::ColorSpace::Linear);
    ASSERT_EQ(t.width, 1024);
    ASSERT_EQ(t.height, 1100);
    for (int j : {0, 1, 75, 76, 77, 1023, 1024, 1025, 1099})
        for (int i : {0, 511, 1023}) {
            EXPECT_EQ(t.texel(i, j).r, float(1099 - j)) << i << "," << j;
            EXPECT_EQ(t.texel(i, j).g, float(i)) << i << "," << j;
        }
}

TEST(SampleFilter, NonFiniteAndHugeCoordinatesStayInRange) {
    Texture t = makeNumbered(4, 3);
    const float inf = std::numeric_limits<float>::infinity();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    t.wrapS = t.wrapT = Wrap::ClampToEdge;
    EXPECT_EQ(core::sampleFilter(t, {1e30f, -1e30f}, Filter::Nearest), t.texel(3, 0));
    EXPECT_EQ(core::sampleFilter(t, {inf, -inf}, Filter::Linear), t.texel(3, 0));
    t.wrapS = t.wrapT = Wrap::ClampToBorder;
    EXPECT_EQ(core::sampleFilter(t, {1e30f, 0.5f}, Filter::Linear), t.borderColor);
    for (Wrap w : kWraps) {
        t.wrapS = t.wrapT = w;
        for (float c : {inf, -inf, nan, 1e30f, -1e30f, 3e9f}) {
            for (Filter f : {Filter::Nearest, Filter::Linear}) {
                glm::vec4 v = core::sampleFilter(t, {c, 0.3f}, f);
                // Whatever it returns is a texel, the border colour or a blend of them: finite.
                EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) &&
                            std::isfinite(v.w))
                    << wrapName(w) << " " << c;
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Mip chains (issue 17): sizes, the box filter's closed forms, level selection, anisotropy.

namespace {

float channelMean(const std::vector<glm::vec4>& t, int c) {
    double s = 0;
    for (const glm::vec4& v : t)
        s += double(v[c]);
    return float(s / double(t.size()));
}

// A texture whose level d is the constant d (every channel), to read back the level(s) chosen.
Texture levelNumbered(int w, int h, Filter minFilter) {
    Texture t;
    t.width = w;
    t.height = h;
    t.texels.assign(size_t(w) * size_t(h), glm::vec4(0));
    t.minFilter = minFilter;
    t.magFilter = Filter::Nearest;
    core::buildMipmaps(t);
    for (size_t d = 0; d < t.mips.size(); ++d)
        std::fill(t.mips[d].texels.begin(), t.mips[d].texels.end(), glm::vec4(float(d + 1)));
    return t;
}

} // namespace

TEST(MipChain, GlLevelSizesForNonPowerOfTwo) {
    EXPECT_EQ(core::mipLevelCount(1, 1), 1);
    EXPECT_EQ(core::mipLevelCount(64, 64), 7);
    EXPECT_EQ(core::mipLevelCount(1024, 1), 11);
    EXPECT_EQ(core::mipLevelCount(37, 10), 6); // 1 + floor(log2 37)
    Texture t = makeNumbered(37, 10);
    core::buildMipmaps(t);
    const glm::ivec2 want[] = {{18, 5}, {9, 2}, {4, 1}, {2, 1}, {1, 1}}; // floor(size / 2^d), at least 1
    ASSERT_EQ(t.mips.size(), 5u);
    for (size_t d = 0; d < 5; ++d) {
        EXPECT_EQ(t.mips[d].width, want[d].x) << "level " << d + 1;
        EXPECT_EQ(t.mips[d].height, want[d].y) << "level " << d + 1;
        EXPECT_EQ(core::mipLevelSize(37, 10, int(d + 1)), want[d]);
        EXPECT_EQ(t.mips[d].texels.size(), size_t(want[d].x * want[d].y));
    }
}

TEST(MipChain, ConstantStaysConstant) {
    Texture t = makeNumbered(37, 10);
    std::fill(t.texels.begin(), t.texels.end(), glm::vec4(0.3f, 0.6f, 0.9f, 1.0f));
    core::buildMipmaps(t);
    for (const core::MipLevel& m : t.mips)
        for (const glm::vec4& v : m.texels) {
            EXPECT_FLOAT_EQ(v.r, 0.3f);
            EXPECT_FLOAT_EQ(v.g, 0.6f);
            EXPECT_FLOAT_EQ(v.b, 0.9f);
            EXPECT_FLOAT_EQ(v.a, 1.0f);
        }
}

TEST(MipChain, CheckerAveragesToGreyAtTheLastLevel) {
    // 8 x 8 squares of 8 x 8 texels: level 3 is the checker at one texel a square, level 4 and
    // below are uniformly grey (each texel covers 2 x 2 squares), the last level is the grey.
    Texture t = core::makeChecker({8, 8}, glm::vec3(1), glm::vec3(0), {64, 64});
    core::buildMipmaps(t);
    ASSERT_EQ(t.mips.size(), 6u);
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i)
            EXPECT_EQ(t.mips[2].texels[size_t(j * 8 + i)].r, (i + j) % 2 == 0 ? 1.0f : 0.0f);
    for (size_t d = 3; d < 6; ++d)
        for (const glm::vec4& v : t.mips[d].texels)
            EXPECT_EQ(v, glm::vec4(0.5f, 0.5f, 0.5f, 1.0f)) << "level " << d + 1;
    // Not a power of two: 6 x 5 squares over 48 x 40 texels (15 squares of each colour).
    Texture n = core::makeChecker({6, 5}, glm::vec3(1), glm::vec3(0), {48, 40});
    core::buildMipmaps(n);
    ASSERT_EQ(n.mips.back().width, 1);
    ASSERT_EQ(n.mips.back().height, 1);
    EXPECT_NEAR(n.mips.back().texels[0].r, 0.5f, 1e-6f);
}

TEST(MipChain, OddSidesWeighSplitTexelsByArea) {
    // 5 -> 2: each child covers 2.5 parent texels, the middle one split in halves.
    Texture t;
    t.width = 5;
    t.height = 1;
    for (float v : {1.0f, 2.0f, 4.0f, 8.0f, 16.0f})
        t.texels.emplace_back(v, 0, 0, 1);
    core::buildMipmaps(t);
    ASSERT_EQ(t.mips.size(), 2u);
    EXPECT_FLOAT_EQ(t.mips[0].texels[0].r, (1 + 2 + 0.5f * 4) / 2.5f);
    EXPECT_FLOAT_EQ(t.mips[0].texels[1].r, (0.5f * 4 + 8 + 16) / 2.5f);
    EXPECT_FLOAT_EQ(t.mips[1].texels[0].r, 31.0f / 5.0f); // the mean of level 0
}

TEST(MipChain, EveryLevelKeepsTheMean) {
    Texture t = makeNumbered(37, 10); // distinct texels, odd and even sides
    core::buildMipmaps(t);
    for (int c = 0; c < 4; ++c) {
        const float m0 = channelMean(t.texels, c);
        for (size_t d = 0; d < t.mips.size(); ++d)
            EXPECT_NEAR(channelMean(t.mips[d].texels, c), m0, 1e-5f * std::max(1.0f, std::fabs(m0)))
                << "level " << d + 1 << " channel " << c;
    }
}

TEST(SampleTexture, MipmapNearestPicksGlLevel) {
    // GL 4.5 eq. 8.15: d = ceil(lambda + 1/2) - 1 above 1/2, clamped to q = 6 (64 x 64).
    for (Filter f : {Filter::NearestMipmapNearest, Filter::LinearMipmapNearest}) {
        Texture t = levelNumbered(64, 64, f);
        const glm::vec2 uv(0.3f, 0.7f);
        EXPECT_EQ(core::sampleTexture(t, uv, 0.0f).r, 0.0f); // magnification
        EXPECT_EQ(core::sampleTexture(t, uv, 0.25f).r, 0.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 0.5f).r, 0.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 0.51f).r, 1.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 1.5f).r, 1.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 1.51f).r, 2.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 5.9f).r, 6.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 40.0f).r, 6.0f);
    }
}

TEST(SampleTexture, MipmapLinearBlendsByFraction) {
    // GL 4.5 eq. 8.16-8.17: (1 - frac) level floor(lambda) + frac level floor(lambda) + 1.
    for (Filter f : {Filter::NearestMipmapLinear, Filter::LinearMipmapLinear}) {
        Texture t = levelNumbered(64, 64, f);
        const glm::vec2 uv(0.3f, 0.7f);
        for (float lambda : {0.125f, 0.5f, 1.0f, 1.25f, 3.75f, 5.5f})
            EXPECT_FLOAT_EQ(core::sampleTexture(t, uv, lambda).r, lambda) << core::filterName(f);
        EXPECT_EQ(core::sampleTexture(t, uv, 6.0f).r, 6.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, 100.0f).r, 6.0f);
        EXPECT_EQ(core::sampleTexture(t, uv, -1.0f).r, 0.0f); // magnification
    }
}

TEST(SampleTextureGrad, AnisotropyDividesTheFootprint) {
    // 16 texels per pixel along x, 2 along y: isotropic lambda = log2 16 = 4; with
    // max_anisotropy 4, N = min(ceil(16 / 2), 4) = 4 samples at lambda = log2(16 / 4) = 2.
    Texture t = levelNumbered(64, 64, Filter::LinearMipmapLinear);
    const glm::vec2 dx(16.0f / 64, 0), dy(0, 2.0f / 64), uv(0.5f, 0.5f);
    EXPECT_FLOAT_EQ(core::sampleTextureGrad(t, uv, dx, dy).r, 4.0f);
    t.maxAnisotropy = 4;
    EXPECT_FLOAT_EQ(core::sampleTextureGrad(t, uv, dx, dy).r, 2.0f);
    t.maxAnisotropy = 16; // N = 8: lambda = 1
    EXPECT_FLOAT_EQ(core::sampleTextureGrad(t, uv, dx, dy).r, 1.0f);
    // The N samples average the major axis: on level 0 of a ramp in s they average to its centre.
    Texture r = makeNumbered(64, 1);
    r.minFilter = r.magFilter = Filter::Linear;
    r.wrapS = Wrap::ClampToEdge;
    r.maxAnisotropy = 4;
    const glm::vec4 centre = core::sampleFilter(r, uv, Filter::Linear);
    EXPECT_NEAR(core::sampleTextureGrad(r, uv, glm::vec2(4.0f / 64, 0), glm::vec2(0, 1.0f)).r, centre.r, 1e-5f);
}

TEST(SceneTexture, MipmappedFiltersAndAnisotropyParse) {
    const std::string text = R"({
  "image": { "width": 16, "height": 12 },
  "camera": { "eye": [0, 3, 5], "target": [0, 0, 0], "up": [0, 1, 0] },
  "materials": { "t": { "diffuse": [1, 1, 1], "texture": { "checker": { "resolution": [48, 40] },
      "min_filter": "nearest_mipmap_linear", "mag_filter": "nearest", "max_anisotropy": 8 } } },
  "lights": [ { "type": "ambient", "color": [1, 1, 1] } ],
  "objects": [ { "shape": "plane", "size": [2, 2], "material": "t" } ]
})";
    core::Scene s = core::loadSceneFromText(text, "test.json", fs::temp_directory_path());
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].minFilter, Filter::NearestMipmapLinear);
    EXPECT_EQ(s.textures[0].magFilter, Filter::Nearest);
    EXPECT_EQ(s.textures[0].maxAnisotropy, 8.0f);
    EXPECT_EQ(s.textures[0].mips.size(), 5u); // 24x20 12x10 6x5 3x2 1x1, built once by the loader
}

TEST(TexelFootprint, ForwardDifferencesInTexelsZeroAtTheLastRowAndColumn) {
    core::Texture tex = core::makeChecker({2, 2}, glm::vec3(1), glm::vec3(0), {64, 32});
    const int w = 5, h = 4;
    std::vector<glm::vec2> uv(size_t(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) uv[size_t(y) * w + x] = {x / 8.0f, y * y / 16.0f}; // v grows faster down
    std::vector<float> rho = core::texelFootprint(tex, uv, w, h);
    ASSERT_EQ(rho.size(), uv.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float expected = x + 1 < w && y + 1 < h ? std::max(64 / 8.0f, (2 * y + 1) * 32 / 16.0f) : 0.0f;
            EXPECT_FLOAT_EQ(rho[size_t(y) * w + x], expected) << x << "," << y;
        }
}
