// `shadediff raster` and `shadediff view` as processes: outputs, the backend choice with and
// without DISPLAY (GLFW on an Xvfb server that xvfb-run starts for the test), the viewer's window,
// and bad input (exit 2 or 3, one line, no file left behind).
#include <fstream>
#include <string>

#include "core/image.h"
#include "gl_test_support.h"

namespace {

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

// Single-quoted for the shell (built with append: GCC 12 -Wrestrict misfires on "'" + s + "'").
std::string q(const std::filesystem::path& p) {
    std::string s = "'";
    s.append(p.string());
    s.push_back('\'');
    return s;
}

size_t lineCount(const std::string& s) {
    size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

TEST(GlCli, RasterWritesExrAndPngWithEgl) {
    gltest::TempDir dir("gl_cli_out");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " raster " + q(scene) + " -o " + q(dir / "a.exr") +
                                     " --verbose --stats",
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("egl"), std::string::npos) << out;
    EXPECT_NE(out.find("GL_RENDERER"), std::string::npos) << out;
    EXPECT_NE(out.find("readback"), std::string::npos) << out;
    core::Image exr = core::readImage(dir / "a.exr");
    EXPECT_EQ(exr.width, 64);
    EXPECT_EQ(exr.height, 48);
    for (const char* ch : {"R", "A", "specular.G", "normal.Z", "depth.Z", "object.id", "uv.U"})
        EXPECT_GE(exr.channelIndex(ch), 0) << ch;
    ASSERT_EQ(gltest::runCommand(q(kExe) + " raster " + q(scene) + " -o " + q(dir / "g.png") +
                                     " --backend egl --shading gouraud --width 32 --height 24",
                                 &out),
              0)
        << out;
    core::Image png = core::readImage(dir / "g.png");
    EXPECT_EQ(png.width, 32);
    EXPECT_EQ(png.height, 24);
}

TEST(GlCli, GlfwUnderXvfbMatchesEgl) {
    gltest::TempDir dir("gl_cli_xvfb");
    auto scene = writeScene(dir);
    std::string out;
    // auto with a DISPLAY: GLFW.
    ASSERT_EQ(gltest::runCommand("xvfb-run -a " + q(kExe) + " raster " + q(scene) + " -o " + q(dir / "auto.exr") +
                                     " --verbose",
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("raster: glfw"), std::string::npos) << out;
    ASSERT_EQ(gltest::runCommand("xvfb-run -a " + q(kExe) + " raster " + q(scene) + " -o " + q(dir / "glfw.exr") +
                                     " --backend glfw --verbose",
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("raster: glfw"), std::string::npos) << out;
    // auto without a DISPLAY: EGL.
    ASSERT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " raster " + q(scene) + " -o " + q(dir / "egl.exr") +
                                     " --verbose",
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("raster: egl"), std::string::npos) << out;
    // The same llvmpipe behind both: the same pixels.
    core::Image a = core::readImage(dir / "glfw.exr"), b = core::readImage(dir / "egl.exr");
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    EXPECT_EQ(a.pixels, b.pixels);
}

TEST(GlCli, ViewOpensAWindowAndSavesAScreenshot) {
    gltest::TempDir dir("gl_cli_view");
    auto scene = writeScene(dir);
    std::string out;
    ASSERT_EQ(gltest::runCommand("xvfb-run -a -s '-screen 0 640x480x24' " + q(kExe) + " view " + q(scene) +
                                     " --frames 5 --screenshot " + q(dir / "shot.png") + " --verbose",
                                 &out),
              0)
        << out;
    EXPECT_NE(out.find("GL_RENDERER"), std::string::npos) << out;
    core::Image shot = core::readImage(dir / "shot.png");
    ASSERT_EQ(shot.width, 64);
    ASSERT_EQ(shot.height, 48);
    // Not blank: the lit sphere in the middle is bright, the corner is the dark background.
    float centre = shot.at(32, 24, 0), corner = shot.at(0, 0, 0);
    EXPECT_GT(centre, 0.3f);
    EXPECT_LT(corner, 0.5f);
    EXPECT_GT(centre - corner, 0.2f);
}

TEST(GlCli, ViewWithoutDisplayIsExit3) {
    gltest::TempDir dir("gl_cli_view3");
    auto scene = writeScene(dir);
    std::string out;
    EXPECT_EQ(gltest::runCommand("env -u DISPLAY " + q(kExe) + " view " + q(scene) + " --frames 1", &out), 3) << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    EXPECT_NE(out.find("xvfb-run"), std::string::npos) << out;
}

TEST(GlCli, BadInputIsOneLineAndLeavesNoFile) {
    gltest::TempDir dir("gl_cli_bad");
    auto scene = writeScene(dir);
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
        int rc = gltest::runCommand("env -u DISPLAY " + q(kExe) + " raster " + q(scene) + " -o " + q(dir / "x.exr") +
                                        " " + c.args,
                                    &out);
        EXPECT_EQ(rc, c.exit) << c.args << ": " << out;
        EXPECT_EQ(lineCount(out), 1u) << c.args << ": " << out;
        EXPECT_EQ(out.rfind("shadediff: error: ", 0), 0u) << c.args << ": " << out;
        EXPECT_FALSE(std::filesystem::exists(dir / "x.exr")) << c.args;
    }
    std::string out;
    EXPECT_EQ(gltest::runCommand(q(kExe) + " raster " + q(dir / "missing.json") + " -o " + q(dir / "x.exr"), &out), 2)
        << out;
    EXPECT_EQ(gltest::runCommand(q(kExe) + " raster " + q(scene) + " -o " + q(dir / "no/such/x.exr"), &out), 3) << out;
    EXPECT_EQ(lineCount(out), 1u) << out;
    size_t files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir.path)) files += e.path().filename() != "scene.json";
    EXPECT_EQ(files, 0u) << "a temporary or partial file was left behind";
}

} // namespace
