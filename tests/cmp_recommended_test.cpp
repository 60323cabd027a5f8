// docs/cli.md's recommended conditions against the cases that motivate them (scenes/default.json at
// 160 x 120, and 640 x 480 for the camera offset, ray-traced, --mask interior): a half-pixel camera offset fails the camera condition, a
// 1-ulp difference in every float passes the driver condition, Gouraud's highlight loss fails the
// shading condition while Phong on the same mesh passes it.
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "cmp/compare.h"
#include "cmp/condition.h"
#include "core/image.h"
#include "core/scene.h"
#include "rt/render.h"

namespace {

// The conditions as docs/cli.md recommends them, with --mask interior.
const std::vector<std::string> kShading = {"specular_loss > 0.2", "flip > 0.03"};
const std::vector<std::string> kCamera = {"over(0.05) > 0.00005"};
const std::vector<std::string> kDriver = {"max_abs > 0.001"};

core::Scene scene() {
    core::Scene s = core::loadScene(std::filesystem::path(SHADEDIFF_SCENES) / "default.json");
    core::setImageSize(s, 160, 120);
    return s;
}

core::Image render(const core::Scene& s, core::ShadingMode mode) {
    rt::RenderOptions o;
    o.progress = false;
    o.shading = mode;
    return core::frameAllLayers(rt::render(s, o));
}

cmp::Verdict judged(const core::Image& ref, const core::Image& test, const std::vector<std::string>& fail) {
    cmp::CompareOptions o;
    o.mask = cmp::MaskMode::Interior;
    cmp::Report r = cmp::compareImages(ref, test, "ref", "test", o);
    std::vector<cmp::Condition> cs;
    for (const std::string& e : fail) cs.push_back(cmp::parseCondition(e, true, "--fail-on"));
    return cmp::judge(r, cs).verdict;
}

class CmpRecommended : public ::testing::Test {
  protected:
    static inline core::Image exact;
    static void SetUpTestSuite() { exact = render(scene(), core::ShadingMode::Exact); }
};

} // namespace

TEST_F(CmpRecommended, HalfPixelCameraOffsetFailsTheCameraCondition) {
    // Eye and target moved sideways by half a pixel at the target's distance, at the docs' two
    // sizes: the camera limit is set by the larger one, where the shift moves the fewest pixels.
    for (auto [w, h] : {std::pair{160, 120}, std::pair{640, 480}}) {
        SCOPED_TRACE(std::to_string(w) + " x " + std::to_string(h));
        core::Scene s = scene();
        core::setImageSize(s, w, h);
        const core::Image reference = w == 160 ? exact : render(s, core::ShadingMode::Exact);
        glm::vec3 f = s.camera.target - s.camera.eye;
        glm::vec3 right = glm::normalize(glm::cross(f, s.camera.up));
        float step = 0.5f * 2.0f * glm::length(f) * std::tan(glm::radians(s.camera.fovy) / 2) / float(s.height);
        s.camera.eye += step * right;
        s.camera.target += step * right;
        core::Image shifted = render(s, core::ShadingMode::Exact);
        EXPECT_EQ(judged(reference, shifted, kCamera), cmp::Verdict::Fail);
        EXPECT_EQ(judged(reference, shifted, kDriver), cmp::Verdict::Fail);
        EXPECT_EQ(judged(reference, reference, kCamera), cmp::Verdict::Pass);
    }
}

TEST_F(CmpRecommended, OneUlpPassesTheDriverCondition) {
    // Every float of every layer but object.id (ids stay whole numbers) one ulp away from zero.
    core::Image ulp = exact;
    const size_t nc = ulp.channels.size(), id = size_t(ulp.channelIndex("object.id"));
    size_t changed = 0;
    for (size_t i = 0; i < ulp.pixels.size(); ++i)
        if (float& v = ulp.pixels[i]; v != 0.0f && i % nc != id) {
            v = std::nextafter(v, 2 * v);
            ++changed;
        }
    ASSERT_GT(changed, ulp.pixels.size() / 4);
    const std::vector<std::string> all = {kDriver[0], kCamera[0], kShading[0], kShading[1]};
    EXPECT_EQ(judged(exact, ulp, all), cmp::Verdict::Pass);
    // The driver condition is tight: a 1% dimmer image fails it.
    core::Image dim = exact;
    int r = dim.channelIndex("R"), g = dim.channelIndex("G"), b = dim.channelIndex("B");
    for (size_t i = 0; i < dim.pixels.size() / dim.channels.size(); ++i)
        for (int c : {r, g, b}) dim.pixels[i * dim.channels.size() + size_t(c)] *= 0.99f;
    EXPECT_EQ(judged(exact, dim, kDriver), cmp::Verdict::Fail);
    EXPECT_EQ(judged(exact, dim, kCamera), cmp::Verdict::Pass);
}

TEST_F(CmpRecommended, GouraudFailsTheShadingConditionPhongPasses) {
    core::Scene s = scene();
    EXPECT_EQ(judged(exact, render(s, core::ShadingMode::Gouraud), kShading), cmp::Verdict::Fail);
    EXPECT_EQ(judged(exact, render(s, core::ShadingMode::Phong), kShading), cmp::Verdict::Pass);
}
