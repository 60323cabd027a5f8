// Textures on a quad seen head-on: nearest hits texel centres exactly, linear matches the GL
// formula written here, every wrap mode outside [0, 1], and the min/mag choice follows the pixel
// footprint from ray differentials.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rt/render.h"
#include "rt_reference.h"

namespace {

// Camera at z = 1 looking at the z = 0 plane with fovy 90 and a square image: the view covers
// exactly [-1, 1]^2, so pixel centre (x + 0.5, y + 0.5) of an N x N image sees
// s = (x + 0.5) / N, t = 1 - (y + 0.5) / N on a quad with uvs [0, 1]^2 scaled by `uvScale` + `uvOffset`.
core::Scene quadScene(int n, core::Texture tex, float uvScale = 1, float uvOffset = 0) {
    core::Scene s = rtref::baseScene(n, n);
    s.camera.eye = {0, 0, 1};
    s.camera.fovy = 90;
    s.lights.push_back(rtref::ambientLight({1, 1, 1}));
    core::Material& m = s.materials[0];
    m.ambient = glm::vec3(1); // colour = ka * T * Ia = T exactly
    m.diffuse = glm::vec3(0);
    m.specular = glm::vec3(0);
    m.emission = glm::vec3(0);
    m.texture = 0;
    s.textures.push_back(std::move(tex));
    glm::vec3 corners[4] = {{-1, 1, 0}, {1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
    glm::vec2 uvs[4] = {{0, 1}, {1, 1}, {0, 0}, {1, 0}};
    for (auto& uv : uvs) uv = uv * uvScale + uvOffset;
    core::Object obj;
    obj.shape = core::Shape::Quad;
    obj.mesh = core::makeQuad(corners, uvs);
    obj.material = 0;
    s.objects.push_back(obj);
    return s;
}

// A texture whose every texel differs: value encodes (i, j).
core::Texture ramp(int w, int h) {
    core::Texture t;
    t.name = "ramp";
    t.width = w;
    t.height = h;
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) t.texels.push_back({float(i + 1) / w, float(j + 1) / h, float((i * 7 + j * 3) % 11) / 10, 1});
    return t;
}

// GL's wrap of an integer texel index; -1 = border.
int wrapRef(int i, int size, core::Wrap w) {
    switch (w) {
    case core::Wrap::Repeat: return ((i % size) + size) % size;
    case core::Wrap::ClampToEdge: return std::clamp(i, 0, size - 1);
    case core::Wrap::ClampToBorder: return (i < 0 || i >= size) ? -1 : i;
    case core::Wrap::MirroredRepeat: {
        int period = 2 * size;
        int m = ((i % period) + period) % period;
        return m < size ? m : period - 1 - m;
    }
    }
    return -1;
}

glm::dvec4 texelRef(const core::Texture& t, int i, int j) {
    int a = wrapRef(i, t.width, t.wrapS), b = wrapRef(j, t.height, t.wrapT);
    if (a < 0 || b < 0) return glm::dvec4(t.borderColor);
    return glm::dvec4(t.texel(a, b));
}

// GL 4.5 section 8.14: nearest = floor(u * size); linear = lerp around u * size - 0.5.
glm::dvec4 sampleRef(const core::Texture& t, double s, double tt, core::Filter f) {
    double u = s * t.width, v = tt * t.height;
    if (f == core::Filter::Nearest) return texelRef(t, int(std::floor(u)), int(std::floor(v)));
    double x = u - 0.5, y = v - 0.5;
    int i0 = int(std::floor(x)), j0 = int(std::floor(y));
    double a = x - i0, b = y - j0;
    return (1 - a) * (1 - b) * texelRef(t, i0, j0) + a * (1 - b) * texelRef(t, i0 + 1, j0) +
           (1 - a) * b * texelRef(t, i0, j0 + 1) + a * b * texelRef(t, i0 + 1, j0 + 1);
}

// Compares every pixel with the reference at the pixel centre's uv. Returns the max error.
double maxTextureError(const core::Scene& s, core::Filter filter, float uvScale, float uvOffset) {
    rt::RenderOptions opt;
    opt.shading = core::ShadingMode::Phong;
    opt.progress = false;
    core::Frame f = rt::render(s, opt);
    const int n = s.width;
    double worst = 0;
    for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
            double su = (x + 0.5) / n * uvScale + uvOffset, tv = (1 - (y + 0.5) / n) * uvScale + uvOffset;
            glm::dvec4 ref = sampleRef(s.textures[0], su, tv, filter);
            glm::vec4 got = f.color[size_t(y) * n + x];
            EXPECT_EQ(f.object[size_t(y) * n + x], 1u);
            for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(got[k]) - ref[k]));
        }
    }
    return worst;
}

TEST(RayTexture, NearestAndLinearHitTexelCentresExactly) {
    // 8 x 8 pixels over 8 x 8 texels: every pixel centre is a texel centre.
    for (core::Filter filter : {core::Filter::Nearest, core::Filter::Linear}) {
        core::Texture t = ramp(8, 8);
        t.minFilter = t.magFilter = filter;
        core::Scene s = quadScene(8, t);
        rt::RenderOptions opt;
        opt.shading = core::ShadingMode::Phong;
        opt.progress = false;
        core::Frame f = rt::render(s, opt);
        for (int y = 0; y < 8; ++y) {
            for (int x = 0; x < 8; ++x) {
                glm::vec4 texel = t.texel(x, 7 - y); // GL row 0 is the bottom
                glm::vec4 got = f.color[size_t(y) * 8 + x];
                for (int k = 0; k < 3; ++k) {
                    if (filter == core::Filter::Nearest) EXPECT_EQ(got[k], texel[k]) << x << "," << y;
                    else EXPECT_NEAR(got[k], texel[k], 1e-5f) << x << "," << y;
                }
            }
        }
    }
}

TEST(RayTexture, LinearMatchesTheGlFormula) {
    core::Texture t = ramp(8, 8);
    t.minFilter = t.magFilter = core::Filter::Linear;
    EXPECT_LE(maxTextureError(quadScene(64, t), core::Filter::Linear, 1, 0), 2e-5);
}

TEST(RayTexture, EveryWrapModeOutsideTheUnitSquare) {
    // uvs from -1 to 2: three periods across 48 pixels (4 pixels per texel, no nearest ties).
    for (core::Wrap wrap : {core::Wrap::Repeat, core::Wrap::MirroredRepeat, core::Wrap::ClampToEdge,
                            core::Wrap::ClampToBorder}) {
        for (core::Filter filter : {core::Filter::Nearest, core::Filter::Linear}) {
            SCOPED_TRACE(int(wrap) * 10 + int(filter));
            core::Texture t = ramp(4, 4);
            t.wrapS = t.wrapT = wrap;
            t.minFilter = t.magFilter = filter;
            t.borderColor = {0.9f, 0.1f, 0.4f, 1};
            double err = maxTextureError(quadScene(48, t, 3, -1), filter, 3, -1);
            if (filter == core::Filter::Nearest) EXPECT_EQ(err, 0.0);
            else EXPECT_LE(err, 2e-5);
        }
    }
}

TEST(RayTexture, MinOrMagFilterFromRayDifferentials) {
    // min = nearest, mag = linear. 64 pixels over 8 texels magnify (lambda < 0): linear.
    // 16 pixels over 240 texels minify (lambda = log2(15) > 0): nearest.
    core::Texture small = ramp(8, 8);
    small.minFilter = core::Filter::Nearest;
    small.magFilter = core::Filter::Linear;
    EXPECT_LE(maxTextureError(quadScene(64, small), core::Filter::Linear, 1, 0), 2e-5);
    core::Texture big = ramp(240, 240); // 15 texels per pixel: centres fall mid-texel, no ties
    big.minFilter = core::Filter::Nearest;
    big.magFilter = core::Filter::Linear;
    EXPECT_EQ(maxTextureError(quadScene(16, big), core::Filter::Nearest, 1, 0), 0.0);
    // And the other way round, so that the choice is shown to switch, not fixed.
    big.minFilter = core::Filter::Linear;
    big.magFilter = core::Filter::Nearest;
    EXPECT_LE(maxTextureError(quadScene(16, big), core::Filter::Linear, 1, 0), 2e-5);
}

// A mipmapped texture whose level d holds the constant d, so a pixel's value is the level (or the
// blend of levels) the ray caster chose.
core::Texture levelNumbered(int size, core::Filter minFilter) {
    core::Texture t;
    t.width = t.height = size;
    t.texels.assign(size_t(size) * size_t(size), glm::vec4(0, 0, 0, 1));
    t.minFilter = minFilter;
    t.magFilter = core::Filter::Nearest;
    core::buildMipmaps(t);
    for (size_t d = 0; d < t.mips.size(); ++d)
        std::fill(t.mips[d].texels.begin(), t.mips[d].texels.end(), glm::vec4(float(d + 1), float(d + 1), float(d + 1), 1));
    return t;
}

TEST(RayTexture, MipLevelFromTheFootprintInBothLodModes) {
    // Head-on, uv is affine in the pixel position: rho = texels / pixels exactly, the same from
    // ray differentials and from quad differences. 96 texels over 16 pixels: lambda = log2 6.
    const double lambda = std::log2(6.0);
    for (rt::Lod lod : {rt::Lod::Analytic, rt::Lod::Quad}) {
        for (core::Filter f : {core::Filter::LinearMipmapLinear, core::Filter::NearestMipmapNearest}) {
            core::Scene s = quadScene(16, levelNumbered(96, f));
            rt::RenderOptions o;
            o.shading = core::ShadingMode::Phong;
            o.progress = false;
            o.lod = lod;
            core::Frame fr = rt::render(s, o);
            // Blend of levels 2 and 3 by frac(lambda); the nearest level is ceil(lambda + 1/2) - 1 = 3.
            const double want = f == core::Filter::LinearMipmapLinear ? lambda : 3.0;
            double worst = 0;
            for (const glm::vec4& c : fr.color)
                worst = std::max(worst, std::abs(double(c.r) - want));
            EXPECT_LE(worst, 1e-5) << core::filterName(f) << (lod == rt::Lod::Quad ? " quad" : " analytic");
        }
    }
}

} // namespace
