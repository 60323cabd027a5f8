#pragma once
// Shared by the gl_* tests: the scenes they render, the "interior" mask, error metrics over it,
// rendering through the driver under test, and running the shadediff executable. Every GL test
// draws through EGL (Mesa llvmpipe on CI; softpipe in the ".softpipe" runs of tests/gl_drivers.cmake);
// when no context can be made the test fails with gl::Context's message (it never skips).
//
// The driver under test, from the environment (docs/cli.md, "The agreement suite on your driver"):
//   SHADEDIFF_TEST_EGL_DEVICE    draw on this EGL device (an index or name, as raster --device)
//   SHADEDIFF_TEST_GL_RENDERER   every render must come from a driver whose GL_RENDERER contains
//                                this text (default: GALLIUM_DRIVER's value, when that is set), so
//                                a driver choice the GL library ignored fails the test
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <glm/gtc/constants.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "core/shapes.h"
#include "gl/render.h"
#include "test_support.h"

namespace gltest {

// Small images keep CI fast (the bound: 256x192).
inline constexpr int kWidth = 256;
inline constexpr int kHeight = 192;

inline std::string envOr(const char* name, const std::string& fallback = "") {
    const char* v = std::getenv(name);
    return v ? std::string(v) : fallback;
}

// Options for the driver under test: EGL, on SHADEDIFF_TEST_EGL_DEVICE when set.
inline gl::RenderOptions driverOptions(core::ShadingMode mode = core::ShadingMode::Phong) {
    gl::RenderOptions o;
    o.shading = mode;
    o.backend = gl::Backend::Egl;
    o.device = envOr("SHADEDIFF_TEST_EGL_DEVICE");
    return o;
}

// Checks that a render came from the driver SHADEDIFF_TEST_GL_RENDERER names (when set).
inline void expectDriver(const gl::RenderStats& stats) {
    std::string want = envOr("SHADEDIFF_TEST_GL_RENDERER", envOr("GALLIUM_DRIVER"));
    if (!want.empty()) {
        EXPECT_NE(stats.renderer.find(want), std::string::npos)
            << "SHADEDIFF_TEST_GL_RENDERER asks for '" << want << "' but GL_RENDERER is '" << stats.renderer
            << "' (was GALLIUM_DRIVER or the device choice ignored?)";
    }
}

// gl::render through the driver under test (backend and device taken from driverOptions when
// `o` leaves them at their defaults), checked with expectDriver.
inline core::Frame render(const core::Scene& scene, gl::RenderOptions o, gl::RenderStats* statsOut = nullptr) {
    if (o.backend == gl::Backend::Auto) o.backend = gl::Backend::Egl;
    if (o.device.empty()) o.device = envOr("SHADEDIFF_TEST_EGL_DEVICE");
    gl::RenderStats stats;
    core::Frame f = gl::render(scene, o, &stats);
    expectDriver(stats);
    if (statsOut) *statsOut = stats;
    return f;
}

inline core::Scene loadAt(const std::string& name, int width = kWidth, int height = kHeight) {
    core::Scene s = core::loadScene(std::filesystem::path(SHADEDIFF_SCENES) / name);
    core::setImageSize(s, width, height);
    return s;
}

using testutil::ambientLight;

// A tessellated sphere over a plane lit by all four light types (a spot cone that falls on both),
// used when scenes/all-lights.json is missing. Shininess 80, as the platform notes' experiment.
inline core::Scene allLightsInCode(int width = kWidth, int height = kHeight) {
    core::Scene s;
    s.width = width;
    s.height = height;
    s.background = {0.05f, 0.05f, 0.1f};
    s.camera.eye = {0, 1.5f, 4.5f};
    s.camera.target = {0, 0.2f, 0};
    s.camera.fovy = 45;
    core::Material red;
    red.ambient = {0.2f, 0.05f, 0.05f};
    red.diffuse = {0.7f, 0.2f, 0.2f};
    red.specular = {0.8f, 0.8f, 0.8f};
    red.shininess = 80;
    core::Material grey;
    grey.ambient = grey.diffuse = {0.5f, 0.55f, 0.5f};
    grey.specular = {0.3f, 0.3f, 0.3f};
    grey.shininess = 16;
    s.materials = {red, grey};
    core::Object sphere;
    sphere.shape = core::Shape::Sphere;
    sphere.mesh = core::makeSphere({0, 0.5f, 0}, 1.0f, 48, 24);
    sphere.material = 0;
    sphere.mesh.materials.assign(sphere.mesh.triangleCount(), 0);
    core::Object plane;
    plane.shape = core::Shape::Plane;
    plane.mesh = core::makePlane({8, 8}, {8, 8});
    core::transformMesh(plane.mesh, glm::mat4(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.5f, 0, 1));
    plane.material = 1;
    plane.mesh.materials.assign(plane.mesh.triangleCount(), 1);
    s.objects = {sphere, plane};
    core::Light point;
    point.type = core::LightType::Point;
    point.position = {2, 3, 2};
    point.diffuse = point.specular = {0.8f, 0.8f, 0.7f};
    point.attenuation = {1, 0.09f, 0.032f};
    core::Light spot;
    spot.type = core::LightType::Spot;
    spot.position = {-1.5f, 3, 1};
    spot.direction = glm::vec3(1.5f, -3.5f, -1);
    spot.innerAngle = 12;
    spot.outerAngle = 20;
    spot.exponent = 2;
    spot.diffuse = spot.specular = {0.6f, 0.6f, 0.9f};
    core::Light distant;
    distant.type = core::LightType::Distant;
    distant.direction = {-1, -1, -0.5f};
    distant.diffuse = distant.specular = {0.3f, 0.3f, 0.3f};
    s.lights = {ambientLight({0.1f, 0.1f, 0.1f}), point, spot, distant};
    for (auto& l : s.lights) core::finalizeLight(l);
    return s;
}

inline core::Scene allLights(int width = kWidth, int height = kHeight) {
    if (std::filesystem::exists(std::filesystem::path(SHADEDIFF_SCENES) / "all-lights.json"))
        return loadAt("all-lights.json", width, height);
    return allLightsInCode(width, height);
}

// A row of five spheres with shininess 1, 4, 16, 64, 256 under one point light, used when
// scenes/shininess.json is missing.
inline core::Scene shininessInCode(int width = kWidth, int height = kHeight) {
    core::Scene s;
    s.width = width;
    s.height = height;
    s.camera.eye = {0, 0, 9};
    s.camera.fovy = 35;
    const float shininess[5] = {1, 4, 16, 64, 256};
    for (int k = 0; k < 5; ++k) {
        core::Material m;
        m.ambient = {0.05f, 0.05f, 0.1f};
        m.diffuse = {0.2f, 0.3f, 0.7f};
        m.specular = {0.9f, 0.9f, 0.9f};
        m.shininess = shininess[k];
        s.materials.push_back(m);
        core::Object o;
        o.shape = core::Shape::Sphere;
        o.mesh = core::makeSphere({-4.4f + 2.2f * float(k), 0, 0}, 1.0f, 40, 20);
        o.material = k;
        o.mesh.materials.assign(o.mesh.triangleCount(), uint32_t(k));
        s.objects.push_back(o);
    }
    core::Light point;
    point.type = core::LightType::Point;
    point.position = {0, 4, 6};
    s.lights = {ambientLight({0.1f, 0.1f, 0.1f}), point};
    return s;
}

inline core::Scene shininess(int width = kWidth, int height = kHeight) {
    if (std::filesystem::exists(std::filesystem::path(SHADEDIFF_SCENES) / "shininess.json"))
        return loadAt("shininess.json", width, height);
    return shininessInCode(width, height);
}

// Pixels where both renders see the same object and so do all eight neighbours (in both).
inline std::vector<char> interiorMask(const core::Frame& a, const core::Frame& b) {
    std::vector<char> mask(a.pixelCount(), 0);
    for (int y = 1; y + 1 < a.height; ++y)
        for (int x = 1; x + 1 < a.width; ++x) {
            uint32_t id = a.object[size_t(y) * a.width + x];
            if (id == 0) continue;
            bool ok = true;
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dx = -1; dx <= 1 && ok; ++dx) {
                    size_t j = size_t(y + dy) * a.width + size_t(x + dx);
                    ok = a.object[j] == id && b.object[j] == id;
                }
            mask[size_t(y) * a.width + x] = ok;
        }
    return mask;
}

struct ErrorStats {
    size_t pixels = 0;     // pixels in the mask
    size_t nonFinite = 0;  // channel values that are NaN or inf (either image)
    double maxAbs = 0;
    double mse = 0;
    double psnr() const { return mse > 0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity(); }
    size_t worst = 0;      // pixel index of maxAbs
};

// RGB of a layer (color or one of the components) over `mask`.
template <class V>
ErrorStats compareRgb(const std::vector<V>& a, const std::vector<V>& b, const std::vector<char>& mask) {
    ErrorStats s;
    double sum = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        if (!mask[i]) continue;
        ++s.pixels;
        for (int c = 0; c < 3; ++c) {
            double va = a[i][c], vb = b[i][c];
            if (!std::isfinite(va) || !std::isfinite(vb)) {
                ++s.nonFinite;
                continue;
            }
            double d = std::abs(va - vb);
            sum += d * d;
            if (d > s.maxAbs) {
                s.maxAbs = d;
                s.worst = i;
            }
        }
    }
    s.mse = s.pixels ? sum / double(3 * s.pixels) : 0;
    return s;
}

inline std::string describe(const ErrorStats& s, int width) {
    std::ostringstream o;
    o << s.pixels << " interior pixels, PSNR " << s.psnr() << " dB, max abs " << s.maxAbs << " at ("
      << s.worst % size_t(width) << ", " << s.worst / size_t(width) << "), " << s.nonFinite << " non-finite";
    return o.str();
}

// Runs a shell command line; returns its exit status, with stdout+stderr in `output`.
inline int runCommand(const std::string& command, std::string* output = nullptr) {
    std::filesystem::path log = std::filesystem::temp_directory_path() /
                                ("gl_test_" + std::to_string(::getpid()) + "_" + std::to_string(std::rand()) + ".log");
    int status = std::system((command + " > '" + log.string() + "' 2>&1").c_str());
    if (output) *output = testutil::readFile(log);
    std::filesystem::remove(log);
    if (status == -1) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// `command` as a shell command under its own Xvfb (xvfb-run -a, `serverArgs` for Xvfb), for
// runCommand. The X authority is a file of the command's own (mktemp), so xvfb-run makes no
// temporary folder: its removal of that folder once failed under a parallel ctest, and xvfb-run
// then exited 5 in place of the command's status, with a line of its own in the output.
inline std::string underXvfb(const std::string& command, const std::string& serverArgs = "-screen 0 640x480x24") {
    return "f=$(mktemp) && { xvfb-run -a -f \"$f\" -s '" + serverArgs + "' " + command +
           "; s=$?; rm -f \"$f\"; exit $s; }";
}

using testutil::TempDir;

} // namespace gltest
