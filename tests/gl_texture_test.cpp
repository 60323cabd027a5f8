// GL's sampler (GL_RGBA32F with the scene's wrap and filter state) against core's CPU sampler in
// the ray caster, on a quad seen at a grazing angle so that both magnification (near) and
// minification (far) occur, with uvs spanning [-1.5, 2.5] so every wrap mode acts.
// Bounds (issue): linear max abs <= 2e-3 (the float lerp is exact on llvmpipe, the rest is the
// interpolated uv); nearest identical except <= 0.1 % of pixels (texel-boundary ties).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/texture.h"
#include "gl/context.h"
#include "gl/render.h"
#include "gl/renderer.h"
#include "gl_test_support.h"
#include "rt/render.h"

namespace {

// A 32x32 texture of unrelated colours per texel (a hash), so any texel mix-up shows.
core::Texture noiseTexture(core::Wrap wrap, core::Filter filter) {
    core::Texture t;
    t.name = "noise";
    t.width = 32;
    t.height = 32;
    t.texels.resize(32 * 32);
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i) {
            uint32_t h = (uint32_t(i) * 73856093u) ^ (uint32_t(j) * 19349663u);
            h = (h ^ (h >> 13)) * 0x5bd1e995u;
            t.texels[size_t(j) * 32 + i] = {float(h & 255) / 255.0f, float((h >> 8) & 255) / 255.0f,
                                            float((h >> 16) & 255) / 255.0f, 1.0f};
        }
    t.wrapS = t.wrapT = wrap;
    t.minFilter = t.magFilter = filter;
    t.borderColor = {1.0f, 0.0f, 1.0f, 1.0f};
    return t;
}

// The quad lies on y = 0 and runs away from a low camera; its colour is the texture itself
// (ka = 1 under a unit ambient light, kd = ks = 0), so the total is T(uv).
core::Scene texturedQuad(core::Wrap wrap, core::Filter filter) {
    core::Scene s;
    s.width = gltest::kWidth;
    s.height = gltest::kHeight;
    s.camera.eye = {0, 0.6f, 2.2f};
    s.camera.target = {0, 0, -1};
    s.camera.fovy = 50;
    s.textures = {noiseTexture(wrap, filter)};
    core::Material m;
    m.ambient = glm::vec3(1);
    m.diffuse = glm::vec3(0);
    m.specular = glm::vec3(0);
    m.texture = 0;
    s.materials = {m};
    const glm::vec3 corners[4] = {{-2, 0, -6}, {2, 0, -6}, {-2, 0, 2}, {2, 0, 2}}; // tl, tr, bl, br from above
    const glm::vec2 uvs[4] = {{-1.5f, 2.5f}, {2.5f, 2.5f}, {-1.5f, -1.5f}, {2.5f, -1.5f}};
    core::Object quad;
    quad.shape = core::Shape::Quad;
    quad.mesh = core::makeQuad(corners, uvs);
    quad.mesh.materials.assign(quad.mesh.triangleCount(), 0);
    quad.material = 0;
    s.objects = {quad};
    s.lights = {gltest::ambientLight(glm::vec3(1))};
    return s;
}


class GlTexture : public ::testing::TestWithParam<std::tuple<core::Wrap, core::Filter>> {};

TEST_P(GlTexture, MatchesRayCasterSampler) {
    auto [wrap, filter] = GetParam();
    core::Scene s = texturedQuad(wrap, filter);
    rt::RenderOptions ro;
    ro.shading = core::ShadingMode::Phong;
    ro.progress = false;
    gl::RenderOptions go;
    go.shading = core::ShadingMode::Phong;
    go.backend = gl::Backend::Egl;
    core::Frame ray = rt::render(s, ro);
    core::Frame raster = gltest::render(s, go);
    std::vector<char> mask = gltest::interiorMask(ray, raster);

    // The view must hold both regimes: texel footprints below and above one pixel, from the uv
    // layer's differences between neighbours (GL's rho), and uvs beyond both ends of [0, 1].
    const int w = s.width;
    float rhoMin = 1e9f, rhoMax = 0, uMin = 1e9f, uMax = -1e9f;
    for (int y = 1; y + 1 < s.height; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            size_t i = size_t(y) * w + x;
            if (!mask[i] || !mask[i + 1] || !mask[i + w]) continue;
            glm::vec2 dx = (ray.uv[i + 1] - ray.uv[i]) * 32.0f, dy = (ray.uv[i + w] - ray.uv[i]) * 32.0f;
            float rho = std::max(glm::length(dx), glm::length(dy));
            rhoMin = std::min(rhoMin, rho);
            rhoMax = std::max(rhoMax, rho);
            uMin = std::min({uMin, ray.uv[i].x, ray.uv[i].y});
            uMax = std::max({uMax, ray.uv[i].x, ray.uv[i].y});
        }
    ASSERT_LT(rhoMin, 0.7f) << "no magnification in view";
    ASSERT_GT(rhoMax, 1.5f) << "no minification in view";
    ASSERT_LT(uMin, -0.5f);
    ASSERT_GT(uMax, 1.5f);

    auto stats = gltest::compareRgb(ray.color, raster.color, mask);
    SCOPED_TRACE(std::string(core::wrapName(wrap)) + (filter == core::Filter::Linear ? " linear: " : " nearest: ") +
                 gltest::describe(stats, w));
    ASSERT_GT(stats.pixels, size_t(s.width * s.height / 3));
    EXPECT_EQ(stats.nonFinite, 0u);
    if (filter == core::Filter::Linear) {
        EXPECT_LE(stats.maxAbs, 2e-3);
    } else {
        size_t differ = 0;
        for (size_t i = 0; i < mask.size(); ++i)
            if (mask[i] && glm::vec3(ray.color[i]) != glm::vec3(raster.color[i])) ++differ;
        EXPECT_LE(double(differ), 1e-3 * double(stats.pixels)) << differ << " pixels pick another texel";
    }
    if (wrap == core::Wrap::ClampToBorder) { // the border colour is seen where uv leaves [0, 1]
        size_t border = 0;
        for (size_t i = 0; i < mask.size(); ++i)
            border += mask[i] && glm::vec3(raster.color[i]) == glm::vec3(1, 0, 1);
        EXPECT_GT(border, stats.pixels / 10);
    }
}

INSTANTIATE_TEST_SUITE_P(AllWrapsAndFilters, GlTexture,
                         ::testing::Combine(::testing::Values(core::Wrap::Repeat, core::Wrap::MirroredRepeat,
                                                              core::Wrap::ClampToEdge, core::Wrap::ClampToBorder),
                                            ::testing::Values(core::Filter::Nearest, core::Filter::Linear)));

} // namespace

// ---------------------------------------------------------------------------------------------
// Mipmaps (issue 17): the chain core builds is what GL holds, and GL's level selection agrees
// with the ray caster's `--lod quad` on a receding plane.

namespace {

core::Scene mipmappedQuad(core::Filter minFilter) {
    core::Scene s = texturedQuad(core::Wrap::Repeat, core::Filter::Linear);
    core::Texture& t = s.textures[0];
    t.minFilter = minFilter;
    t.magFilter = core::Filter::Linear;
    core::buildMipmaps(t);
    return s;
}

} // namespace

TEST(GlMipmap, LevelsReadBackBitIdentical) {
    // Not a power of two, so GL's floor(size / 2^d) sizes are exercised: 37x10 -> ... -> 1x1.
    core::Scene s = texturedQuad(core::Wrap::Repeat, core::Filter::Linear);
    core::Texture t;
    t.name = "npot";
    t.width = 37;
    t.height = 10;
    for (int j = 0; j < 10; ++j)
        for (int i = 0; i < 37; ++i)
            t.texels.emplace_back(float(i) / 37.0f, float(j) / 10.0f, float((i * 7 + j * 3) % 11) / 11.0f, 1.0f);
    t.minFilter = core::Filter::LinearMipmapLinear;
    core::buildMipmaps(t);
    s.textures = {t};
    gl::Context ctx(gl::Backend::Egl, gltest::envOr("SHADEDIFF_TEST_EGL_DEVICE"));
    gl::SceneRenderer renderer(s, 8, 8);
    std::vector<core::MipLevel> got = renderer.readTextureLevels(0);
    ASSERT_EQ(got.size(), t.mips.size() + 1) << "levels GL holds";
    for (size_t d = 0; d < got.size(); ++d) {
        const int w = d == 0 ? t.width : t.mips[d - 1].width, h = d == 0 ? t.height : t.mips[d - 1].height;
        const std::vector<glm::vec4>& want = d == 0 ? t.texels : t.mips[d - 1].texels;
        ASSERT_EQ(got[d].width, w) << "level " << d;
        ASSERT_EQ(got[d].height, h) << "level " << d;
        size_t differ = 0;
        for (size_t k = 0; k < want.size(); ++k)
            differ += std::memcmp(&want[k], &got[d].texels[k], sizeof(glm::vec4)) != 0;
        EXPECT_EQ(differ, 0u) << "level " << d << ": texels not bit-identical";
    }
}

class GlMipmap : public ::testing::TestWithParam<core::Filter> {};

TEST_P(GlMipmap, AgreesWithRayCasterQuadLod) {
    const core::Filter filter = GetParam();
    core::Scene s = mipmappedQuad(filter);
    rt::RenderOptions ro;
    ro.shading = core::ShadingMode::Phong;
    ro.progress = false;
    ro.lod = rt::Lod::Quad;
    core::Frame ray = rt::render(s, ro);
    core::Frame raster = gltest::render(s, gltest::driverOptions());
    std::vector<char> mask = gltest::interiorMask(ray, raster);
    auto stats = gltest::compareRgb(ray.color, raster.color, mask);
    SCOPED_TRACE(std::string(core::filterName(filter)) + ": " + gltest::describe(stats, s.width));
    ASSERT_GT(stats.pixels, size_t(s.width * s.height / 3));
    EXPECT_EQ(stats.nonFinite, 0u);
    if (filter == core::Filter::NearestMipmapNearest || filter == core::Filter::LinearMipmapNearest) {
        // One level per quad from the same rho: llvmpipe's integer level (the exponent of rho^2
        // rounded) is GL's ceil(lambda + 1/2) - 1 but at exact ties. Measured: 113 dB.
        EXPECT_GE(stats.psnr(), 60.0);
    } else {
        // llvmpipe's lambda for a blend of two levels is 1/2 log2(rho^2) with log2 replaced by its
        // chord between powers of two, at most 0.0861 / 2 below GL's (docs/shading-model.md,
        // "Level of detail"); the blend weight moves by as much, and texels lie in [0, 1].
        // Measured: about 50-54 dB, 113 dB with that approximation in the ray caster.
        EXPECT_LE(stats.maxAbs, 0.0431 + 1e-4);
        EXPECT_GE(stats.psnr(), 45.0);
    }

    // Analytic differentials against the quad's: the same image up to the level-of-detail shift
    // between a derivative at the pixel and a difference across the quad (measured: 33-52 dB).
    ro.lod = rt::Lod::Analytic;
    core::Frame analytic = rt::render(s, ro);
    auto a = gltest::compareRgb(analytic.color, ray.color, mask);
    SCOPED_TRACE(std::string("analytic vs quad: ") + gltest::describe(a, s.width));
    EXPECT_GE(a.psnr(), 30.0);
    EXPECT_LT(a.psnr(), 200.0) << "the two derivative modes gave the same image: --lod has no effect";
}

INSTANTIATE_TEST_SUITE_P(MipmappedFilters, GlMipmap,
                         ::testing::Values(core::Filter::NearestMipmapNearest, core::Filter::LinearMipmapNearest,
                                           core::Filter::NearestMipmapLinear, core::Filter::LinearMipmapLinear),
                         [](const ::testing::TestParamInfo<core::Filter>& info) {
                             return std::string(core::filterName(info.param));
                         });

// The physics of mipmaps: against a supersampled reference (the ray caster, 256 samples a pixel,
// nearest on level 0: the checker's true area average over each pixel), linear_mipmap_linear's
// error far away, where a pixel covers many texels, falls below linear's, which aliases there.
TEST(GlMipmapPhysics, TrilinearBeatsLinearFarAwayOnTheChecker) {
    core::Scene s = texturedQuad(core::Wrap::Repeat, core::Filter::Nearest);
    s.width = 128;
    s.height = 96;
    s.textures = {core::makeChecker({8, 8}, glm::vec3(1), glm::vec3(0), {64, 64})};
    rt::RenderOptions ro;
    ro.shading = core::ShadingMode::Phong;
    ro.progress = false;
    ro.spp = 256;
    core::Frame reference = rt::render(s, ro);
    ro.spp = 1;
    core::Frame centres = rt::render(s, ro); // the uv layer at pixel centres, for the footprint

    auto rasterWith = [&](core::Filter minFilter) {
        core::Scene t = s;
        t.textures[0].minFilter = minFilter;
        t.textures[0].magFilter = core::Filter::Linear;
        if (core::isMipmapped(minFilter)) core::buildMipmaps(t.textures[0]);
        return gltest::render(t, gltest::driverOptions());
    };
    core::Frame linear = rasterWith(core::Filter::Linear), trilinear = rasterWith(core::Filter::LinearMipmapLinear);

    // Far: more than 4 texels a pixel (GL's rho from the centres' uv differences).
    std::vector<char> far = gltest::interiorMask(reference, linear);
    const int w = s.width;
    const std::vector<float> rho = core::texelFootprint(s.textures[0], centres.uv, s.width, s.height);
    for (size_t i = 0; i < far.size(); ++i) far[i] = far[i] && rho[i] > 4.0f;
    auto lin = gltest::compareRgb(reference.color, linear.color, far);
    auto tri = gltest::compareRgb(reference.color, trilinear.color, far);
    SCOPED_TRACE("linear: " + gltest::describe(lin, w) + "; linear_mipmap_linear: " + gltest::describe(tri, w));
    std::printf("far pixels vs 256 spp: linear %s; linear_mipmap_linear %s\n", gltest::describe(lin, w).c_str(),
                gltest::describe(tri, w).c_str());
    ASSERT_GT(lin.pixels, 200u) << "too few far pixels in view";
    EXPECT_LT(tri.mse, 0.5 * lin.mse) << "mipmapping did not remove the far aliasing";
}
