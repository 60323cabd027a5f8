// `raster --shader`: the example shaders of examples/shaders/ against our built-in lighting. The
// correct ones reproduce it; each student bug changes the image exactly where its error predicts.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "gl/render.h"

namespace fs = std::filesystem;

namespace {

const fs::path kShaders = fs::path(SHADEDIFF_SOURCE_DIR) / "examples" / "shaders";

core::Scene scene(const fs::path& file, core::SpecularModel model = core::SpecularModel::Phong) {
    core::Scene s = core::loadScene(file);
    core::setImageSize(s, 64, 48);
    s.specularModel = model;
    return s;
}

core::Frame render(const core::Scene& s, const std::string& shader = "") {
    gl::RenderOptions o;
    o.shading = core::ShadingMode::Phong;
    if (!shader.empty()) {
        o.shaderFile = (kShaders / shader).string();
        o.shaderSource = core::readInputFile(kShaders / shader, "shader file");
    }
    return gl::render(s, o);
}

float maxDiff(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    float m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, glm::length(a[i] - b[i]));
    return m;
}

double sum(const std::vector<glm::vec3>& a) {
    double s = 0;
    for (const glm::vec3& v : a) s += double(v.x + v.y + v.z);
    return s;
}

} // namespace

TEST(UserShader, TheCorrectShadersReproduceOurLighting) {
    for (auto [shader, model] : {std::pair{"phong.glsl", core::SpecularModel::Phong},
                                 std::pair{"blinn-phong.glsl", core::SpecularModel::BlinnPhong}})
        for (const char* file : {"default.json", "spot.json", "all-lights.json"}) {
            SCOPED_TRACE(std::string(shader) + " on " + file);
            const core::Scene s = scene(fs::path(SHADEDIFF_SCENES) / file, model);
            const core::Frame ours = render(s), theirs = render(s, shader);
            EXPECT_LT(maxDiff(ours.specular, theirs.specular), 1e-5f);
            EXPECT_LT(maxDiff(ours.diffuse, theirs.diffuse), 1e-5f);
            EXPECT_LT(maxDiff(ours.ambient, theirs.ambient), 1e-5f);
            EXPECT_GT(sum(ours.specular), 0.0);
        }
}

TEST(UserShader, UnnormalizedHalfVectorInflatesOnlyTheHighlights) {
    const core::Scene s = scene(fs::path(SHADEDIFF_SCENES) / "default.json", core::SpecularModel::BlinnPhong);
    const core::Frame ours = render(s), bug = render(s, "bug-unnormalized-half.glsl");
    size_t gained = 0;
    for (size_t i = 0; i < ours.pixelCount(); ++i) {
        const float o = ours.specular[i].x, b = bug.specular[i].x;
        if (b > 0) { // only where N.L > 0 (the one point light's diffuse is there) and N.H > 0
            EXPECT_GT(ours.diffuse[i].x, 0.0f) << "specular on the unlit side, pixel " << i;
        }
        gained += b > o * 1.01f;
    }
    EXPECT_GT(gained, 10u);
    EXPECT_GT(sum(bug.specular), 2 * sum(ours.specular));
    EXPECT_LT(maxDiff(ours.diffuse, bug.diffuse), 1e-5f); // diffuse untouched
}

TEST(UserShader, SpecularWithoutTheNdotLTestLightsTheUnlitSide) {
    const core::Scene s = scene(kShaders / "backlit.json");
    const core::Frame ours = render(s), bug = render(s, "bug-specular-without-ndotl.glsl");
    size_t extra = 0;
    for (size_t i = 0; i < ours.pixelCount(); ++i) {
        if (bug.specular[i].x <= ours.specular[i].x + 1e-6f) continue;
        ++extra;
        // Only where the point light does not reach the surface (N.L <= 0: no diffuse from it).
        EXPECT_EQ(ours.diffuse[i].x, 0.0f) << "pixel " << i;
    }
    EXPECT_GT(extra, 20u);
}

TEST(UserShader, ForgottenAttenuationBrightensEverythingLit) {
    const core::Scene s = scene(fs::path(SHADEDIFF_SCENES) / "default.json"); // attenuation [1, 0.02, 0.005]
    const core::Frame ours = render(s), bug = render(s, "bug-no-attenuation.glsl");
    for (size_t i = 0; i < ours.pixelCount(); ++i) {
        EXPECT_GE(bug.diffuse[i].x, ours.diffuse[i].x * (1 - 1e-6f)) << "pixel " << i;
        if (ours.diffuse[i].x > 0) {
            EXPECT_GT(bug.diffuse[i].x, ours.diffuse[i].x * 1.05f) << "pixel " << i;
        }
    }
    EXPECT_LT(maxDiff(ours.ambient, bug.ambient), 1e-6f);
}

TEST(UserShader, CompileAndLinkErrorsNameTheFileAndLine) {
    const core::Scene s = scene(fs::path(SHADEDIFF_SCENES) / "default.json");
    gl::RenderOptions o;
    o.shaderFile = "broken.glsl";
    o.shaderSource = "Components userShade(vec3 P, vec3 N, vec3 V, vec2 uv, Material m) {\n"
                     "    Components c;\n    c.ambient = vec3(0.0)\n    return c;\n}\n";
    try {
        gl::render(s, o);
        FAIL() << "a syntax error was accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_EQ(std::string(e.what()).rfind("broken.glsl:4: ", 0), 0u) << e.what();
    }
    o.shaderSource = "float notTheEntryPoint() { return 1.0; }\n";
    try {
        gl::render(s, o);
        FAIL() << "a shader without userShade was accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("broken.glsl: the shader does not link"), std::string::npos) << e.what();
    }
}
