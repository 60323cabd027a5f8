// The case that failed on softpipe: two-sided shading of a front face in phong and gouraud (the
// normal layer came out as minus the ray caster's, diffuse and specular 0), pinned on every driver
// the suite runs on, with the back face and the one-sided rule beside it; and the two minimal
// reproducers of the driver behaviours behind it (docs/gl-drivers.md), run on the driver under test.
#include <cmath>

#include "gl_driver_probe.h"
#include "gl_test_support.h"
#include "rt/render.h"

namespace {

// A quad at z = -2 whose front (counter-clockwise, normal +Z) faces a camera at the origin, lit by
// a point light on the side the camera is on.
core::Scene quadScene(bool fromBehind, bool twoSided) {
    core::Scene s;
    s.width = 96;
    s.height = 72;
    s.twoSided = twoSided;
    s.camera.eye = fromBehind ? glm::vec3(0, 0, -4) : glm::vec3(0, 0, 0);
    s.camera.target = {0, 0, -2};
    s.camera.fovy = 60;
    core::Material m;
    m.diffuse = {0.7f, 0.6f, 0.5f};
    m.specular = {0.5f, 0.5f, 0.5f};
    m.shininess = 20;
    s.materials = {m};
    const glm::vec3 corners[4] = {{-1, 1, -2}, {1, 1, -2}, {-1, -1, -2}, {1, -1, -2}};
    const glm::vec2 uvs[4] = {{0, 1}, {1, 1}, {0, 0}, {1, 0}};
    core::Object quad;
    quad.mesh = core::makeQuad(corners, uvs);
    quad.mesh.materials.assign(quad.mesh.triangleCount(), 0);
    quad.material = 0;
    s.objects = {quad};
    core::Light point;
    point.type = core::LightType::Point;
    point.position = fromBehind ? glm::vec3(0.3f, 0.4f, -3.5f) : glm::vec3(0.3f, 0.4f, -0.5f);
    s.lights = {gltest::ambientLight(glm::vec3(0.1f)), point};
    for (auto& l : s.lights) core::finalizeLight(l);
    return s;
}

// Over the quad's interior: the raster normal equals the ray caster's and the expected +-Z, and
// diffuse (and the total) agree with the ray caster; `lit` says whether diffuse is non-zero.
void expectFacing(const core::Scene& s, core::ShadingMode mode, float normalZ, bool lit, const char* what) {
    SCOPED_TRACE(std::string(what) + ", " + core::toString(mode));
    rt::RenderOptions ro;
    ro.shading = mode;
    ro.progress = false;
    core::Frame ray = rt::render(s, ro);
    core::Frame raster = gltest::render(s, gltest::driverOptions(mode));
    std::vector<char> mask = gltest::interiorMask(ray, raster);
    size_t pixels = 0;
    double diffuseSum = 0;
    for (size_t i = 0; i < mask.size(); ++i) {
        if (!mask[i]) continue;
        ++pixels;
        ASSERT_NEAR(raster.normal[i].z, normalZ, 1e-5f) << "pixel " << i << ": ray " << ray.normal[i].z;
        ASSERT_NEAR(raster.normal[i].z, ray.normal[i].z, 1e-5f) << "pixel " << i;
        diffuseSum += raster.diffuse[i].r;
    }
    EXPECT_GT(pixels, 2000u);
    if (lit) {
        EXPECT_GT(diffuseSum / double(pixels), 0.05);
    } else {
        EXPECT_EQ(diffuseSum, 0.0);
    }
    EXPECT_LE(gltest::compareRgb(ray.diffuse, raster.diffuse, mask).maxAbs, 1e-4);
    EXPECT_LE(gltest::compareRgb(ray.specular, raster.specular, mask).maxAbs, 1e-4);
    EXPECT_LE(gltest::compareRgb(ray.color, raster.color, mask).maxAbs, 1e-4);
}

const core::ShadingMode kModes[] = {core::ShadingMode::Phong, core::ShadingMode::Gouraud, core::ShadingMode::Flat};

TEST(GlFacing, TwoSidedFrontFaceKeepsItsNormal) {
    for (auto mode : kModes) expectFacing(quadScene(false, true), mode, 1.0f, true, "two-sided front");
}

TEST(GlFacing, TwoSidedBackFaceIsShadedWithTheFlippedNormal) {
    for (auto mode : kModes) expectFacing(quadScene(true, true), mode, -1.0f, true, "two-sided back");
}

TEST(GlFacing, OneSidedFacesKeepTheirNormal) {
    for (auto mode : kModes) {
        expectFacing(quadScene(false, false), mode, 1.0f, true, "one-sided front");
        expectFacing(quadScene(true, false), mode, 1.0f, false, "one-sided back (light behind the normal)");
    }
}

// On softpipe of Mesa 22.3 (the .softpipe runs on CI) the driver must show both behaviours the
// renderer works around, so that those runs really exercise them; elsewhere each is only reported.
bool expectSoftpipeBugs(const gltest::DriverContext& dc) { return gltest::isMeasuredSoftpipe(dc); }

// Reproducer 1: `uTwoSided && !gl_FrontFacing` (the form surface.frag had) against the form it has
// now, `gl_FrontFacing || !uTwoSided`. x = the tested expression, y = gl_FrontFacing, as +-1.
TEST(GlDriverBugs, FrontFacingNegation) {
    gltest::DriverContext dc;
    const std::string head = "#version 330 core\nuniform bool uTwoSided;\nlayout(location = 0) out vec4 o0;\n";
    const std::string oldForm = head + "void main() { bool flip = uTwoSided && !gl_FrontFacing;\n"
                                       "  o0 = vec4(flip ? 1.0 : -1.0, gl_FrontFacing ? 1.0 : -1.0, 0.0, 1.0); }\n";
    const std::string newForm = head + "void main() { bool asGiven = gl_FrontFacing || !uTwoSided;\n"
                                       "  o0 = vec4(asGiven ? 1.0 : -1.0, gl_FrontFacing ? 1.0 : -1.0, 0.0, 1.0); }\n";
    bool oldWrong = false;
    for (bool ccw : {true, false})
        for (bool twoSided : {true, false}) {
            SCOPED_TRACE(std::string(ccw ? "counter-clockwise" : "clockwise") + (twoSided ? ", two-sided" : ", one-sided"));
            glm::vec4 now = gltest::drawProbe(newForm, ccw, twoSided);
            ASSERT_EQ(now.w, 1.0f) << "nothing drawn";
            EXPECT_EQ(now.y, ccw ? 1.0f : -1.0f) << "gl_FrontFacing itself";
            EXPECT_EQ(now.x, ccw || !twoSided ? 1.0f : -1.0f) << "gl_FrontFacing || !uTwoSided";
            glm::vec4 before = gltest::drawProbe(oldForm, ccw, twoSided);
            oldWrong = oldWrong || before.x != (!ccw && twoSided ? 1.0f : -1.0f);
        }
    std::printf("uTwoSided && !gl_FrontFacing is %s on this driver\n", oldWrong ? "WRONG" : "right");
    if (expectSoftpipeBugs(dc)) {
        EXPECT_TRUE(oldWrong) << "softpipe no longer shows the front-facing bug";
    }
}

// Reproducer 2: a fragment stage that reads gl_PrimitiveID (no geometry stage), which flat shading
// used, against the flat varying it uses now. x = 2 marks a drawn pixel.
TEST(GlDriverBugs, PrimitiveIdInTheFragmentStage) {
    gltest::DriverContext dc;
    const std::string head = "#version 330 core\nlayout(location = 0) out vec4 o0;\n";
    glm::vec4 withId = gltest::drawProbe(head + "void main() { o0 = vec4(2.0, float(gl_PrimitiveID), 0.0, 1.0); }\n",
                                         true, true);
    glm::vec4 without = gltest::drawProbe(head + "void main() { o0 = vec4(2.0, 0.0, 0.0, 1.0); }\n", true, true);
    EXPECT_EQ(without.x, 2.0f) << "a constant fragment stage drew nothing";
    bool idWrong = withId.x != 2.0f || withId.y != 0.0f;
    std::printf("a fragment stage reading gl_PrimitiveID %s on this driver\n", idWrong ? "draws WRONG" : "draws right");
    if (expectSoftpipeBugs(dc)) {
        EXPECT_TRUE(idWrong) << "softpipe no longer shows the gl_PrimitiveID bug";
    }
}

} // namespace
