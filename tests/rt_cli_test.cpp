// `shadediff ray` through the real executable: a good render writes every AOV; bad input exits 2
// or 3 with one stderr line and leaves no output file behind.
#include <gtest/gtest.h>

// GCC 12 reports a false -Wrestrict inside std::string's operator+ on "literal" + string chains
// (GCC bug 105329); this file only builds command lines that way.
#pragma GCC diagnostic ignored "-Wrestrict"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include "core/image.h"

namespace fs = std::filesystem;

namespace {

const char* kScene = R"({
  "image": { "width": 48, "height": 32, "background": [0.1, 0.2, 0.3] },
  "camera": { "eye": [0, 0.5, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fovy": 45, "near": 0.1, "far": 100 },
  "materials": { "red": { "diffuse": [0.7, 0.1, 0.1], "specular": [1, 1, 1], "shininess": 32 } },
  "lights": [ { "type": "ambient", "color": [0.1, 0.1, 0.1] },
              { "type": "point", "position": [2, 3, 2], "diffuse": [1, 1, 1], "specular": [1, 1, 1] },
              { "type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "inner_angle": 20, "outer_angle": 30 },
              { "type": "distant", "direction": [-1, -1, -1], "diffuse": [0.5, 0.5, 0.5] } ],
  "objects": [ { "shape": "sphere", "center": [0, 0, 0], "radius": 1, "segments": 32, "rings": 16, "material": "red" } ]
})";

struct Result {
    int code = -1;
    std::string err;
    std::string out;
};

class RayCli : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("rt_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
                std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
        scene_ = dir_ / "scene.json";
        std::ofstream(scene_) << kScene;
    }
    void TearDown() override { fs::remove_all(dir_); }

    Result run(const std::string& args) {
        fs::path err = dir_ / "stderr.txt", out = dir_ / "stdout.txt";
        std::string cmd;
        for (const std::string& piece : {std::string("\""), std::string(SHADEDIFF_EXE), std::string("\" ray "), args,
                                         std::string(" >\""), out.string(), std::string("\" 2>\""), err.string(),
                                         std::string("\"")})
            cmd += piece;
        int status = std::system(cmd.c_str());
        Result r;
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        std::stringstream e, o;
        e << std::ifstream(err).rdbuf();
        o << std::ifstream(out).rdbuf();
        r.err = e.str();
        r.out = o.str();
        fs::remove(err);
        fs::remove(out);
        return r;
    }

    // Exit code, exactly one stderr line naming `fragment`, and no file left in the folder but the scene.
    void expectFailure(const std::string& args, int code, const std::string& fragment) {
        SCOPED_TRACE(args);
        Result r = run(args);
        EXPECT_EQ(r.code, code) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_NE(r.err.find("shadediff: error: "), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
        for (const auto& e : fs::recursive_directory_iterator(dir_))
            EXPECT_EQ(e.path(), scene_) << "left behind: " << e.path();
    }

    fs::path dir_, scene_;
};

TEST_F(RayCli, WritesEveryAovIntoExrAndStats) {
    fs::path out = dir_ / "out.exr";
    Result r = run("\"" + scene_.string() + "\" -o \"" + out.string() + "\" --stats --threads 2");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("Mrays/s"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("bvh"), std::string::npos) << r.out;
    core::Image img = core::readImage(out);
    EXPECT_EQ(img.width, 48);
    EXPECT_EQ(img.height, 32);
    for (const char* c : {"R", "G", "B", "A", "ambient.R", "diffuse.G", "specular.B", "emission.R", "normal.X",
                          "depth.Z", "object.id", "uv.U", "uv.V"})
        EXPECT_GE(img.channelIndex(c), 0) << c;
    int id = img.channelIndex("object.id");
    EXPECT_EQ(img.at(24, 16, id), 1.0f); // the sphere in the middle
    EXPECT_EQ(img.at(0, 0, id), 0.0f);   // background in the corner
}

TEST_F(RayCli, PngOneLayerAndOverrides) {
    fs::path png = dir_ / "out.png";
    Result r = run("\"" + scene_.string() + "\" -o \"" + png.string() + "\" --shading gouraud --spp 4 --width 20 --height 10");
    ASSERT_EQ(r.code, 0) << r.err;
    core::Image img = core::readImage(png);
    EXPECT_EQ(img.width, 20);
    EXPECT_EQ(img.height, 10);
    fs::path depth = dir_ / "depth.exr";
    r = run("\"" + scene_.string() + "\" -o \"" + depth.string() + "\" --aov depth --shading flat --shadows");
    ASSERT_EQ(r.code, 0) << r.err;
    core::Image d = core::readImage(depth);
    ASSERT_EQ(d.channels.size(), 1u);
    EXPECT_GT(d.at(24, 16, 0), 2.5f); // the sphere's front is about 3 units from the eye
    EXPECT_LT(d.at(24, 16, 0), 3.5f);
    fs::remove(png);
    fs::remove(depth);
}

TEST_F(RayCli, UnreadableScene) {
    expectFailure("\"" + (dir_ / "missing.json").string() + "\" -o \"" + (dir_ / "o.exr").string() + "\"", 2,
                  "missing.json");
}

TEST_F(RayCli, SppNotASquare) {
    expectFailure("\"" + scene_.string() + "\" -o \"" + (dir_ / "o.exr").string() + "\" --spp 3", 2, "--spp 3");
}

TEST_F(RayCli, ZeroSizeImage) {
    expectFailure("\"" + scene_.string() + "\" -o \"" + (dir_ / "o.exr").string() + "\" --width 0", 2, "--width 0");
    expectFailure("\"" + scene_.string() + "\" -o \"" + (dir_ / "o.png").string() + "\" --height 0", 2, "--height 0");
}

TEST_F(RayCli, OutputInMissingFolder) {
    expectFailure("\"" + scene_.string() + "\" -o \"" + (dir_ / "nope" / "o.exr").string() + "\"", 3, "nope");
}

TEST_F(RayCli, RefusesToOverwriteTheScene) {
    fs::path copy = dir_ / "scene.json";
    Result r = run("\"" + scene_.string() + "\" -o \"" + copy.string() + "\"");
    EXPECT_EQ(r.code, 2) << r.err;
    std::stringstream s;
    s << std::ifstream(scene_).rdbuf();
    EXPECT_EQ(s.str(), kScene);
}

TEST_F(RayCli, UnknownShadingMode) {
    expectFailure("\"" + scene_.string() + "\" -o \"" + (dir_ / "o.exr").string() + "\" --shading smooth", 2, "smooth");
}

// The image module (OpenImageIO) is loaded on the first image read or write, from the folder of
// libshadediff_core.so. With a copy of core alone found first (LD_LIBRARY_PATH over the RUNPATH),
// what reads no image still runs, and writing the render is one exit-3 line naming the module's path.
TEST_F(RayCli, MissingImageModuleIsAnEnvironmentError) {
    const fs::path lib = dir_ / "lib", core = SHADEDIFF_CORE_LIBRARY;
    fs::create_directories(lib);
    fs::copy_file(core, lib / core.filename());
    const char* old = std::getenv("LD_LIBRARY_PATH");
    const std::string saved = old ? old : "";
    ::setenv("LD_LIBRARY_PATH", lib.c_str(), 1);
    const std::string out = (dir_ / "o.exr").string();
    Result help = run("--help"); // `ray --help` reads no image
    Result r = run("\"" + scene_.string() + "\" -o \"" + out + "\"");
    // A truncated module (the loader would map it and die of SIGBUS past its end): one line, exit 3.
    {
        std::ifstream in(core.parent_path() / "libshadediff_image.so", std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::ofstream(lib / "libshadediff_image.so", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    }
    Result cut = run("\"" + scene_.string() + "\" -o \"" + out + "\"");
    if (old) ::setenv("LD_LIBRARY_PATH", saved.c_str(), 1);
    else ::unsetenv("LD_LIBRARY_PATH");
    EXPECT_EQ(help.code, 0) << help.err;
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("shadediff: error: " + out + ": cannot load the image module " +
                         (lib / "libshadediff_image.so").string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("cannot open shared object file"), std::string::npos) << r.err; // dlerror()'s words
    EXPECT_EQ(cut.code, 3) << cut.err;
    EXPECT_EQ(std::count(cut.err.begin(), cut.err.end(), '\n'), 1) << cut.err;
    EXPECT_NE(cut.err.find("libshadediff_image.so (OpenImageIO): it is truncated"), std::string::npos) << cut.err;
    EXPECT_FALSE(fs::exists(out));
}

} // namespace
