// `shadediff raster` and `shadediff view` as processes: outputs, the backend choice with and
// without DISPLAY (GLFW on an Xvfb server that xvfb-run starts for the test), the viewer's window,
// and bad input (exit 2 or 3, one line, no file left behind).
#include <fstream>
#include <iterator>
#include <string>

#include "core/image.h"
#include "gl_test_support.h"
#include "test_support.h"

namespace {

using testutil::lineCount;
using testutil::q;

const std::string kExe = SHADEDIFF_EXE;

// A small scene written next to the outputs: a sphere under a point light.
std::filesystem::path writeScene(const gltest::TempDir& dir) {
    auto file = dir / "scene.json";
    std::ofstream(file) << R"({
  // a lit sphere, for the process-level tests
  "image": { "width": 64, "height": 48, "background": [0.1, 0.1, 0.2] },
  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.8, 0.3, 0.3], "specular": [1, 1, 1], "shininess": 32 } },
  "lights": [ { "type": "ambient", "color": [0.1, 0.1, 0.1] },
              { "type": "point", "position": [2, 2, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1, "material": "m" } ]
})";
    return file;
}

// `ENV shadediff raster SCENE ARGS`, ENV a command prefix such as "env -u DISPLAY " (EGL; under a
// display, gltest::underXvfb); returns the exit status, the output in `out`.
int raster(const std::string& env, const std::filesystem::path& scene, const std::string& args, std::string* out) {
    return gltest::runCommand(env + q(kExe) + " raster " + q(scene) + " " + args, out);
}

// Each test in its own fresh folder (named after the test, so that tests run in parallel and leave
// nothing behind) with the scene written in it.
class GlCli : public ::testing::Test {
protected:
    gltest::TempDir dir{std::string("gl_cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()};
    std::filesystem::path scene = writeScene(dir);
};

TEST_F(GlCli, RasterWritesExrAndPngWithEgl) {
    std::string out;
    ASSERT_EQ(raster("env -u DISPLAY ", scene, "-o " + q(dir / "a.exr") + " --verbose --stats", &out), 0) << out;
    EXPECT_NE(out.find("egl"), std::string::npos) << out;
    EXPECT_NE(out.find("GL_RENDERER"), std::string::npos) << out;
    EXPECT_NE(out.find("readback"), std::string::npos) << out;
    core::Image exr = core::readImage(dir / "a.exr");
    EXPECT_EQ(exr.width, 64);
    EXPECT_EQ(exr.height, 48);
    for (const char* ch : {"R", "A", "specular.G", "normal.Z", "depth.Z", "object.id", "uv.U"})
        EXPECT_GE(exr.channelIndex(ch), 0) << ch;
    ASSERT_EQ(
        raster("", scene, "-o " + q(dir / "g.png") + " --backend egl --shading gouraud --width 32 --height 24", &out),
        0)
        << out;
    core::Image png = core::readImage(dir / "g.png");
    EXPECT_EQ(png.width, 32);
    EXPECT_EQ(png.height, 24);
}

TEST_F(GlCli, GlfwUnderXvfbMatchesEgl) {
    std::string out;
    // auto with a DISPLAY: GLFW.
    ASSERT_EQ(gltest::runCommand(gltest::underXvfb(q(kExe) + " raster " + q(scene) + " -o " + q(dir / "auto.exr") + " --verbose"), &out), 0) << out;
    EXPECT_NE(out.find("raster: glfw"), std::string::npos) << out;
    ASSERT_EQ(gltest::runCommand(gltest::underXvfb(q(kExe) + " raster " + q(scene) + " -o " + q(dir / "glfw.exr") + " --backend glfw --verbose"), &out), 0) << out;
    EXPECT_NE(out.find("raster: glfw"), std::string::npos) << out;
    // auto without a DISPLAY: EGL.
    ASSERT_EQ(raster("env -u DISPLAY ", scene, "-o " + q(dir / "egl.exr") + " --verbose", &out), 0) << out;
    EXPECT_NE(out.find("raster: egl"), std::string::npos) << out;
    // The same llvmpipe behind both: the same pixels.
    core::Image a = core::readImage(dir / "glfw.exr"), b = core::readImage(dir / "egl.exr");
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    EXPECT_EQ(a.pixels, b.pixels);
}

TEST_F(GlCli, ViewOpensAWindowAndSavesAScreenshot) {
    std::string out;
    ASSERT_EQ(gltest::runCommand(gltest::underXvfb(q(kExe) + " view " + q(scene) + " --frames 5 --screenshot " +
                                                   q(dir / "shot.png") + " --verbose --no-hud"),
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("GL_RENDERER"), std::string::npos) << out;
    core::Image shot = core::readImage(dir / "shot.png");
    ASSERT_EQ(shot.width, 64);
    ASSERT_EQ(shot.height, 48);
    // Not blank: the lit sphere in the middle is bright, the corner is the dark background (no HUD:
    // its box would cover most of this small window).
    float centre = shot.at(32, 24, 0), corner = shot.at(0, 0, 0);
    EXPECT_GT(centre, 0.3f);
    EXPECT_LT(corner, 0.5f);
    EXPECT_GT(centre - corner, 0.2f);
}

TEST_F(GlCli, ViewWithoutDisplayIsExit3) {
    std::string out;
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --frames 1", &out), 3) << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_NE(out.find("xvfb-run"), std::string::npos) << out;
}

TEST_F(GlCli, BadInputIsOneLineAndLeavesNoFile) {
    struct Case {
        std::string args;
        int exit;
    };
    const Case cases[] = {
        {"--shading exact", 2},
        {"--shading toon", 2},
        {"--backend vulkan", 2},
        {"--msaa 0", 2},
        {"--aov albedo", 2},
        {"--width 0", 2},
        {"--backend glfw", 3}, // no DISPLAY here
    };
    for (const Case& c : cases) {
        std::string out;
        int rc = raster("env -u DISPLAY ", scene, "-o " + q(dir / "x.exr") + " " + c.args, &out);
        EXPECT_EQ(rc, c.exit) << c.args << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << c.args << ": " << out;
        EXPECT_EQ(out.rfind("shadediff: error: ", 0), 0u) << c.args << ": " << out;
        EXPECT_FALSE(std::filesystem::exists(dir / "x.exr")) << c.args;
    }
    std::string out;
    EXPECT_EQ(raster("", dir / "missing.json", "-o " + q(dir / "x.exr"), &out), 2) << out;
    EXPECT_EQ(raster("", scene, "-o " + q(dir / "no/such/x.exr"), &out), 3) << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    size_t files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir.path)) files += e.path().filename() != "scene.json";
    EXPECT_EQ(files, 0u) << "a temporary or partial file was left behind";
}

// EGL devices: the list names each device and its driver; an index or a name picks one (what
// --verbose then names); a bad index or name is exit 2 in one line, and so is --device with GLFW.
TEST_F(GlCli, EglDevicesAreListedAndPicked) {
    std::string out;
    ASSERT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " raster --list-devices", &out), 0) << out;
    // Here: Mesa's one software device.
    EXPECT_EQ(out.rfind("1 EGL device\n", 0), 0u) << out;
    EXPECT_NE(out.find("0  software  -  GL_VENDOR "), std::string::npos) << out;
    EXPECT_NE(out.find("GL_RENDERER llvmpipe"), std::string::npos) << out;
    for (const char* pick : {"0", "LLVMpipe"}) { // an index, a name in any case
        ASSERT_EQ(raster("env -u DISPLAY ", scene, "-o " + q(dir / "d.exr") + " --device " + pick + " --verbose", &out),
                  0)
            << pick << ": " << out;
        EXPECT_NE(out.find("raster: egl via EGL device 0 (software): GL_VENDOR "), std::string::npos) << out;
        EXPECT_NE(out.find("GL_RENDERER llvmpipe"), std::string::npos) << out;
        EXPECT_NE(out.find("GL_VERSION "), std::string::npos) << out;
    }
    struct Case {
        std::string args;
        std::string says;
    };
    const Case cases[] = {
        {"--device 1", "--device 1: no such EGL device (1 EGL device: 0 llvmpipe"},
        {"--device 99999999999", "no such EGL device"},
        {"--device nvidia", "no EGL device has that name"},
        {"--device ''", "--device '': empty"},
        {"--device ' '", "--device ' ': empty"}, // a space is in nearly every renderer name: blank
        {"--device 0 --backend glfw", "needs --backend egl"},
    };
    for (const Case& c : cases) {
        int rc = raster("env -u DISPLAY ", scene, "-o " + q(dir / "x.exr") + " " + c.args, &out);
        EXPECT_EQ(rc, 2) << c.args << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << c.args << ": " << out;
        EXPECT_NE(out.find(c.says), std::string::npos) << c.args << ": " << out;
        EXPECT_FALSE(std::filesystem::exists(dir / "x.exr")) << c.args;
    }
}

// A render target the driver cannot allocate (16384 x 16384: llvmpipe refuses a texture over
// 1 GiB, without allocating it) is exit 3 naming GL_OUT_OF_MEMORY and the size.
TEST_F(GlCli, RenderTargetsTooLargeAreOutOfMemoryNotIncomplete) {
    std::string out;
    EXPECT_EQ(raster("env -u DISPLAY ", scene, "-o " + q(dir / "big.exr") + " --width 16384 --height 16384", &out), 3)
        << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_NE(out.find("16384x16384 render targets"), std::string::npos) << out;
    EXPECT_NE(out.find("GL_OUT_OF_MEMORY"), std::string::npos) << out;
    EXPECT_EQ(out.find("cannot render into"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "big.exr"));
}

// A broken driver path: libEGL's own warnings stay off stderr, which holds our one line (exit 3);
// with EGL_LOG_LEVEL set by the user, libEGL speaks again.
TEST_F(GlCli, BrokenDriverPathIsOneLine) {
    for (const char* env : {"LIBGL_DRIVERS_PATH=/nonexistent", "LIBGL_DRIVERS_PATH=/nonexistent GALLIUM_DRIVER=softpipe"}) {
        for (const char* args : {"--backend egl", "--backend auto", "--device 0"}) {
            std::string out;
            EXPECT_EQ(gltest::runCommand("env -u DISPLAY -u EGL_LOG_LEVEL " + std::string(env) + " " + q(kExe) +
                                             " raster " + q(scene) + " -o " + q(dir / "x.exr") + " " + args,
                                         &out),
                      3)
                << env << " " << args << ": " << out;
            EXPECT_EQ(lineCount(out), 1u) << env << " " << args << ": " << out;
            EXPECT_EQ(out.rfind("shadediff: error: ", 0), 0u) << out;
            EXPECT_EQ(out.find("libEGL"), std::string::npos) << out;
        }
    }
    std::string out;
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY EGL_LOG_LEVEL=warning LIBGL_DRIVERS_PATH=/nonexistent " + q(kExe) +
                                     " raster " + q(scene) + " -o " + q(dir / "x.exr") + " --backend egl",
                                 &out),
              3)
        << out;
    EXPECT_NE(out.find("libEGL warning"), std::string::npos) << "the user's EGL_LOG_LEVEL is kept: " << out;

    // `diff --shader` without GL: one line naming the shader (no ray-twin notice before it), exit 3,
    // before any render, and no report folder.
    const std::string shader = std::string(SHADEDIFF_SOURCE_DIR) + "/examples/shaders/phong.glsl";
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY -u EGL_LOG_LEVEL LIBGL_DRIVERS_PATH=/nonexistent " + q(kExe) + " diff " +
                                     q(scene) + " --shader mine=" + q(shader) + " --out " + q(dir / "report") +
                                     " --width 32 --height 24",
                                 &out),
              3)
        << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_EQ(out.rfind("shadediff: error: --shader mine: a user shader needs an OpenGL 3.3 context (", 0), 0u) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "report"));
}

// view --screenshot never writes over a file the scene read (a texture here), directly or
// through a link: exit 2 naming it, before any window opens (no display needed to refuse).
TEST_F(GlCli, ViewScreenshotNeverOverwritesAnInput) {
    std::filesystem::copy_file(std::filesystem::path(SHADEDIFF_SCENES) / "textures" / "crate.png", dir / "tex.png");
    auto scene = dir / "scene.json";
    std::ofstream(scene) << R"({
  "image": { "width": 32, "height": 24 },
  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.8, 0.8, 0.8], "texture": { "file": "tex.png" } } },
  "lights": [ { "type": "ambient", "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1, "material": "m" } ]
})";
    std::filesystem::create_symlink(dir / "tex.png", dir / "link.png");
    std::filesystem::create_directory(dir / "sub");
    const auto before = std::filesystem::file_size(dir / "tex.png");
    for (const std::string target : {"tex.png", "link.png", "sub/../tex.png", "scene.json"}) {
        std::string out;
        EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --frames 1 --screenshot " +
                                         q(dir / target),
                                     &out),
                  2)
            << target << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << out;
        EXPECT_NE(out.find("would overwrite the input"), std::string::npos) << target << ": " << out;
    }
    EXPECT_EQ(std::filesystem::file_size(dir / "tex.png"), before);
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.png"));
}

// Screenshots are written to a temporary file renamed into place: a link at the screenshot path
// (to a file the scene did not read) is replaced by the image, the file it pointed to is
// untouched, and no temporary file is left.
TEST_F(GlCli, ViewScreenshotIsWrittenAtomically) {
    std::ofstream(dir / "other.txt") << "not an image";
    std::filesystem::create_symlink(dir / "other.txt", dir / "shot.png");
    std::string out;
    ASSERT_EQ(gltest::runCommand(gltest::underXvfb(q(kExe) + " view " + q(scene) + " --frames 2 --screenshot " +
                                                   q(dir / "shot.png")),
                                 &out),
              0)
        << out;
    EXPECT_FALSE(std::filesystem::is_symlink(dir / "shot.png"));
    EXPECT_EQ(core::readImage(dir / "shot.png").width, 64);
    std::ifstream in(dir / "other.txt");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text, "not an image");
    for (auto& e : std::filesystem::directory_iterator(dir.path))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

} // namespace

// The depth buffer resolves view depths up to 2^20 near (raster/src/render.cpp, docs/scene-format.md):
// a sphere reaching depth 4 renders with near 4e-6 (limit 4.19) exactly as with near 0.1, and with
// near 3.5e-6 (limit 3.67) raster refuses in one line naming near and the near it needs, where it
// used to draw the background with exit 0.
TEST_F(GlCli, NearTooSmallForTheDepthBufferIsOneLineAndJustInsideRenders) {
    auto sceneWithNear = [&](const std::string& near) {
        auto file = dir / ("near_" + near + ".json");
        std::ofstream(file) << R"({ "image": { "width": 16, "height": 12 },
  "camera": { "eye": [0, 0, 3], "target": [0, 0, 0], "near": )" + near + R"(, "far": 10 },
  "lights": [ { "type": "point", "position": [1, 1, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1 } ] })";
        return file;
    };
    std::string out;
    ASSERT_EQ(raster("env -u DISPLAY ", sceneWithNear("0.1"), "-o " + q(dir / "usual.exr"), &out), 0) << out;
    ASSERT_EQ(raster("env -u DISPLAY ", sceneWithNear("4e-6"), "-o " + q(dir / "inside.exr"), &out), 0) << out;
    core::Image usual = core::readImage(dir / "usual.exr"), inside = core::readImage(dir / "inside.exr");
    const int id = usual.channelIndex("object.id");
    ASSERT_GE(id, 0);
    int covered = 0;
    for (int y = 0; y < usual.height; ++y)
        for (int x = 0; x < usual.width; ++x) {
            covered += usual.at(x, y, id) > 0;
            EXPECT_EQ(inside.at(x, y, id), usual.at(x, y, id)) << x << "," << y;
        }
    EXPECT_GT(covered, 50);
    EXPECT_EQ(raster("env -u DISPLAY ", sceneWithNear("3.5e-6"), "-o " + q(dir / "beyond.exr"), &out), 2) << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_NE(out.find("/camera/near 3.5e-06: the rasterizer's 32-bit float depth buffer cannot separate depths beyond 3.67"), std::string::npos) << out;
    EXPECT_NE(out.find("raise near to at least 3.85e-06"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(dir / "beyond.exr"));
}
