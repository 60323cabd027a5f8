// The shared camera: the ray through each pixel centre lands back on that pixel centre through
// GL's matrices (clipFromView * viewFromWorld), and its visible interval starts at depth near.
#include <gtest/gtest.h>

#include "core/camera.h"

namespace {

struct Case {
    core::Camera camera;
    int width, height;
};

std::vector<Case> cases() {
    std::vector<Case> out;
    core::Camera a; // defaults: eye (0, 0, 5) looking at the origin
    out.push_back({a, 64, 48});
    core::Camera b;
    b.eye = {3, 2, -4};
    b.target = {-1, 0.5f, 1};
    b.up = {0.2f, 1, 0.1f};
    b.fovy = 70;
    b.near = 0.5f;
    b.far = 40;
    out.push_back({b, 37, 23}); // odd sizes and a non-square aspect
    core::Camera c;
    c.eye = {0, 10, 0.01f};
    c.target = {0, 0, 0};
    c.up = {0, 0, -1};
    c.fovy = 15;
    c.near = 1;
    c.far = 1000;
    out.push_back({c, 20, 60}); // looking almost straight down, narrow field
    return out;
}

TEST(Camera, PixelCentreRaysProjectBackOntoTheirPixels) {
    for (const Case& k : cases()) {
        const glm::dmat4 clipFromWorld = glm::dmat4(k.camera.clipFromView(float(k.width) / float(k.height))) *
                                         glm::dmat4(k.camera.viewFromWorld());
        double worst = 0;
        for (int y = 0; y < k.height; ++y) {
            for (int x = 0; x < k.width; ++x) {
                core::Ray r = core::cameraRay(k.camera, k.width, k.height, {x + 0.5f, y + 0.5f});
                ASSERT_NEAR(glm::length(r.dir), 1.0f, 1e-6f);
                for (double f : {0.0, 0.37, 1.0}) { // near, inside, far
                    double t = double(r.tNear) + f * (double(r.tFar) - double(r.tNear));
                    glm::dvec4 clip = clipFromWorld * glm::dvec4(glm::dvec3(r.origin) + t * glm::dvec3(r.dir), 1.0);
                    double px = (clip.x / clip.w + 1) / 2 * k.width;  // NDC -> pixels, x to the right
                    double py = (1 - clip.y / clip.w) / 2 * k.height; // y downwards
                    worst = std::max({worst, std::fabs(px - (x + 0.5)), std::fabs(py - (y + 0.5))});
                }
            }
        }
        EXPECT_LT(worst, 1e-4) << "pixels off by up to " << worst;
    }
}

TEST(Camera, RaysStartAtDepthNearAndEndAtDepthFar) {
    for (const Case& k : cases()) {
        const glm::dmat4 view(k.camera.viewFromWorld());
        for (glm::vec2 p : {glm::vec2(0.5f, 0.5f), glm::vec2(k.width - 0.5f, 0.5f),
                            glm::vec2(k.width / 2.0f, k.height / 2.0f), glm::vec2(0.5f, k.height - 0.5f)}) {
            core::Ray r = core::cameraRay(k.camera, k.width, k.height, p);
            auto depth = [&](float t) {
                glm::dvec4 v = view * glm::dvec4(glm::dvec3(r.origin) + double(t) * glm::dvec3(r.dir), 1.0);
                return -v.z; // GL views along -z
            };
            EXPECT_NEAR(depth(r.tNear), k.camera.near, 1e-6 * k.camera.near);
            EXPECT_NEAR(depth(r.tFar), k.camera.far, 1e-6 * k.camera.far);
            EXPECT_EQ(r.origin, k.camera.eye);
        }
    }
}

TEST(Camera, CentreRayIsTheViewAxisAndNdcIsGLs) {
    core::Camera c;
    c.eye = {1, 2, 3};
    c.target = {4, -2, 3};
    core::Ray r = core::cameraRay(c, 100, 50, {50, 25});
    EXPECT_NEAR(glm::length(r.dir - c.forward()), 0.0f, 1e-6f);
    EXPECT_EQ(core::ndcFromPixel({0, 0}, 100, 50), glm::vec2(-1, 1));     // top-left corner
    EXPECT_EQ(core::ndcFromPixel({100, 50}, 100, 50), glm::vec2(1, -1));  // bottom-right corner
    EXPECT_EQ(core::ndcFromPixel({0.5f, 0.5f}, 1, 1), glm::vec2(0, 0));
}

} // namespace
