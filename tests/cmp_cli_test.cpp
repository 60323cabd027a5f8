// End-to-end: the real `shadediff compare` on files written here; exit codes, summary, JSON, maps.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using testutil::q;
using testutil::readFile;

struct Result {
    int code = -1;
    std::string out, err;
};

class CmpCli : public ::testing::Test {
  protected:
    fs::path dir;
    void SetUp() override {
        std::string name = "cmp_cli_";
        name += std::to_string(::getpid());
        name += '_';
        name += ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir = fs::temp_directory_path() / name;
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    void TearDown() override { fs::remove_all(dir); }

    Result run(const std::string& args) {
        Result r;
        std::string cmd = q(SHADEDIFF_EXE);
        cmd += " compare ";
        cmd += args;
        cmd += " >" + q(dir / "stdout") + " 2>" + q(dir / "stderr");
        int status = std::system(cmd.c_str());
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.out = readFile(dir / "stdout");
        r.err = readFile(dir / "stderr");
        return r;
    }

    // A w x h image with R G B (a gradient plus `offset`) and optional layers.
    fs::path write(const std::string& name, int w, int h, float offset, bool withLayers = false,
                   int idShift = 0) {
        core::Image im;
        im.width = w;
        im.height = h;
        im.channels = {"R", "G", "B"};
        if (withLayers) im.channels.insert(im.channels.end(), {"specular.R", "specular.G", "specular.B", "object.id"});
        size_t nc = im.channels.size();
        im.pixels.resize(size_t(w) * h * nc);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                float* p = &im.pixels[(size_t(y) * w + x) * nc];
                p[0] = std::min(1.0f, float(x) / float(w) + offset);
                p[1] = std::min(1.0f, float(y) / float(h) + offset);
                p[2] = 0.5f;
                if (withLayers) {
                    float d = std::hypot(float(x - w / 2), float(y - h / 2));
                    float s = std::max(0.0f, 1.0f - d / 6.0f) * (1.0f - offset * 4);
                    p[3] = p[4] = p[5] = s;
                    p[6] = x < w / 2 + idShift ? 1.0f : 2.0f;
                }
            }
        fs::path file = dir / name;
        core::writeImage(im, file);
        return file;
    }
};

std::string lastLine(const std::string& s) {
    std::string t = s;
    while (!t.empty() && t.back() == '\n') t.pop_back();
    size_t nl = t.rfind('\n');
    return nl == std::string::npos ? t : t.substr(nl + 1);
}

} // namespace

TEST_F(CmpCli, IdenticalFilesPassWithNullPsnr) {
    fs::path a = write("a.exr", 32, 24, 0.0f);
    Result r = run(q(a) + " " + q(a) + " --json " + q(dir / "r.json"));
    EXPECT_EQ(r.code, 0) << r.err;
    // No condition: nothing judged, which is not a pass.
    EXPECT_EQ(lastLine(r.out), "NOT JUDGED (no --fail-on/--warn-on condition)");
    EXPECT_EQ(lastLine(run(q(a) + " " + q(a) + " --quiet").out), "NOT JUDGED");
    EXPECT_EQ(lastLine(run(q(a) + " " + q(a) + " --fail-on 'mae > 0'").out), "PASS");
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    EXPECT_TRUE(j["metrics"]["psnr"].is_null());
    EXPECT_EQ(j["identical"], true);
    EXPECT_EQ(j["metrics"]["mae"], 0.0);
    EXPECT_EQ(j["pixels"], 32 * 24);
    EXPECT_EQ(j["width"], 32);
    EXPECT_EQ(j["mask"], "all");
    EXPECT_DOUBLE_EQ(j["metrics"]["ssim"].get<double>(), 1.0);
}

TEST_F(CmpCli, FailThresholdExitsOne) {
    fs::path a = write("a.exr", 32, 24, 0.0f), b = write("b.exr", 32, 24, 0.1f);
    Result fail = run(q(a) + " " + q(b) + " --metric mae --fail 0.01");
    EXPECT_EQ(fail.code, 1) << fail.out << fail.err;
    EXPECT_EQ(lastLine(fail.out), "FAIL");
    Result warn = run(q(a) + " " + q(b) + " --metric mae --fail 0.5 --warn 0.01");
    EXPECT_EQ(warn.code, 0) << warn.err;
    EXPECT_EQ(lastLine(warn.out), "WARN");
    // psnr: lower is worse, so a 60 dB floor fails and a 10 dB floor passes.
    EXPECT_EQ(run(q(a) + " " + q(b) + " --metric psnr --fail 60").code, 1);
    Result pass = run(q(a) + " " + q(b) + " --metric psnr --fail 10");
    EXPECT_EQ(pass.code, 0);
    EXPECT_EQ(lastLine(pass.out), "PASS");
}

TEST_F(CmpCli, ConditionsJudgeEitherWayAndAreReported) {
    fs::path a = write("a.exr", 32, 24, 0.0f), b = write("b.exr", 32, 24, 0.1f);
    Result fail = run(q(a) + " " + q(b) + " --fail-on 'mae > 0.05' --fail-on 'psnr < 10' --json " + q(dir / "f.json"));
    EXPECT_EQ(fail.code, 1) << fail.out << fail.err;
    EXPECT_EQ(lastLine(fail.out), "FAIL");
    EXPECT_NE(fail.out.find("fail-on    mae > 0.05: mae = 0.0644"), std::string::npos) << fail.out;
    auto j = nlohmann::json::parse(readFile(dir / "f.json"));
    EXPECT_EQ(j["verdict"], "FAIL");
    ASSERT_EQ(j["conditions"].size(), 2u);
    EXPECT_EQ(j["conditions"][0]["triggered"], true);
    EXPECT_EQ(j["conditions"][1]["triggered"], false);
    // The gradient tops out at 1: the largest error is the offset, 0.1, in float rounding.
    EXPECT_GE(j["largest_error"]["x"].get<int>(), 0);
    EXPECT_NEAR(j["largest_error"]["error"].get<double>(), 0.1, 1e-6);
    EXPECT_NE(fail.out.find("largest    0.1"), std::string::npos) << fail.out;
    Result pass = run(q(a) + " " + q(b) + " --fail-on 'mae > 0.5' --fail-on 'over(0.2) > 0'");
    EXPECT_EQ(pass.code, 0) << pass.err;
    EXPECT_EQ(lastLine(pass.out), "PASS");
    Result warn = run(q(a) + " " + q(b) + " --fail-on 'mae > 0.5' --warn-on 'p99 >= 0.05'");
    EXPECT_EQ(warn.code, 0) << warn.err;
    EXPECT_EQ(lastLine(warn.out), "WARN");
    // The old options are a condition too, next to new ones.
    Result both = run(q(a) + " " + q(b) + " --metric ssim,max_abs --fail 0.5 --fail-on 'max_abs > 0.05' --quiet");
    EXPECT_EQ(both.code, 1);
    EXPECT_EQ(lastLine(both.out), "FAIL");
    Result bad = run(q(a) + " " + q(b) + " --fail-on 'mae >> 1'");
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("--fail-on 'mae >> 1'"), std::string::npos) << bad.err;
}

TEST_F(CmpCli, SizeMismatchExitsTwoNamingBothFiles) {
    fs::path a = write("a.exr", 32, 24, 0.0f), b = write("b.exr", 30, 24, 0.0f);
    Result r = run(q(a) + " " + q(b));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("a.exr"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("b.exr"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty());
}

TEST_F(CmpCli, MissingLayerAndUnreadableFileExitTwo) {
    fs::path a = write("a.exr", 16, 16, 0.0f);
    Result layer = run(q(a) + " " + q(a) + " --layer specular");
    EXPECT_EQ(layer.code, 2);
    EXPECT_NE(layer.err.find("specular"), std::string::npos) << layer.err;
    std::ofstream(dir / "junk.exr") << "not an image";
    Result junk = run(q(a) + " " + q(dir / "junk.exr"));
    EXPECT_EQ(junk.code, 2);
    EXPECT_NE(junk.err.find("a.exr"), std::string::npos) << junk.err;
    EXPECT_NE(junk.err.find("junk.exr"), std::string::npos) << junk.err;
    EXPECT_EQ(run(q(a) + " " + q(a) + " --metric psnr,bogus").code, 2);
    EXPECT_EQ(run(q(a) + " " + q(a) + " --mask inside").code, 2);
}

TEST_F(CmpCli, EightBitAgainstFloatIsDecodedAndSaysSo) {
    // The same linear gradient as EXR and as an 8-bit sRGB PNG (written by core's encoder).
    fs::path a = write("a.exr", 32, 24, 0.0f);
    core::Image im = core::readImage(a);
    core::Image png = im;
    for (float& v : png.pixels) v = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
    png.linear = false;
    core::writeImage(png, dir / "a.png");
    Result r = run(q(a) + " " + q(dir / "a.png") + " --json " + q(dir / "r.json"));
    EXPECT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    ASSERT_FALSE(j["notes"].empty());
    EXPECT_NE(j["notes"][0].get<std::string>().find("decoded to linear"), std::string::npos);
    // 8-bit quantization in sRGB: at most half a code step in the encoded value, so the linear
    // difference stays small.
    EXPECT_LT(j["metrics"]["max_abs"].get<double>(), 0.01);
}

TEST_F(CmpCli, MasksAndSpecularAnalysisFromLayers) {
    // The test's object boundary is 2 columns to the right; its specular is 60% of the reference's.
    fs::path a = write("a.exr", 40, 30, 0.0f, true, 0), b = write("b.exr", 40, 30, 0.1f, true, 2);
    Result r = run(q(a) + " " + q(b) + " --mask interior --json " + q(dir / "r.json"));
    EXPECT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    EXPECT_EQ(j["mask"], "interior");
    EXPECT_EQ(j["coverage_mismatch"], 2 * 30);
    // interior drops the mismatching columns 20, 21 and one column either side of both boundaries
    EXPECT_EQ(j["pixels"], (40 - 4) * 30);
    ASSERT_TRUE(j.contains("specular_loss"));
    EXPECT_NEAR(j["specular_loss"].get<double>(), 0.4, 1e-4);
    EXPECT_EQ(j["highlights_missed"], 0);
}

TEST_F(CmpCli, MapsAreWrittenAndReadable) {
    fs::path a = write("a.exr", 64, 48, 0.0f), b = write("b.exr", 64, 48, 0.05f);
    Result r = run(q(a) + " " + q(b) + " --heatmap " + q(dir / "h.png") + " --signed " + q(dir / "s.png") +
                   " --montage " + q(dir / "m.png"));
    EXPECT_EQ(r.code, 0) << r.err;
    core::Image h = core::readImage(dir / "h.png"), s = core::readImage(dir / "s.png"), m = core::readImage(dir / "m.png");
    EXPECT_GT(h.width, 64); // the colour bar sits to the right
    EXPECT_EQ(h.height, 80); // at least the bar's minimum height
    EXPECT_GT(s.width, 64);
    EXPECT_GT(m.width, 3 * 64);
    // The montage's first panel holds the reference: its top-left pixel is the sRGB of (0, 0, 0.5).
    int c = m.channelIndex("B");
    ASSERT_GE(c, 0);
    EXPECT_NEAR(m.at(0, 16, c), 0.7354, 0.005); // sRGB(0.5), below the 16-pixel label strip
    EXPECT_EQ(run(q(a) + " " + q(b) + " --heatmap " + q(a)).code, 2); // never overwrite an input
}

// ---- issue 12: numbers that cannot be trusted are reported and fail; answers are the same on every
// run; a stdout that cannot be written is exit 3.

namespace {

// A w x h RGB EXR whose every value is `v` except pixel (0, 0), which gets `first`.
fs::path writeConstant(const fs::path& file, int w, int h, float v, float first) {
    core::Image im;
    im.width = w;
    im.height = h;
    im.channels = {"R", "G", "B"};
    im.pixels.assign(size_t(w) * size_t(h) * 3, v);
    im.pixels[0] = first;
    core::writeImage(im, file);
    return file;
}

// Runs `shadediff ARGS` with stdout sent to `out` (a path or /dev/full), stderr to dir/stderr.
Result runTo(const fs::path& dir, const std::string& args, const std::string& out) {
    Result r;
    std::string cmd = q(SHADEDIFF_EXE);
    cmd += " " + args + " >" + out + " 2>" + q(dir / "stderr");
    int status = std::system(cmd.c_str());
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = readFile(dir / "stderr");
    return r;
}

size_t lines(const std::string& s) { return size_t(std::count(s.begin(), s.end(), '\n')); }

} // namespace

TEST_F(CmpCli, AllNanImageFailsEveryMetricAndIsCounted) {
    const float nan = std::nanf("");
    fs::path a = writeConstant(dir / "a.exr", 16, 16, 0.5f, 0.5f), n = writeConstant(dir / "n.exr", 16, 16, nan, nan);
    // The example of the issue: max_abs used to drop the NaN and pass with 0.
    Result r = run(q(a) + " " + q(n) + " --metric max_abs --fail 0.01 --json " + q(dir / "r.json"));
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_EQ(lastLine(r.out), "FAIL");
    EXPECT_NE(r.out.find("max_abs    nan"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("256 NaN and 0 infinite pixels"), std::string::npos) << r.out;
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    EXPECT_TRUE(j["metrics"]["max_abs"].is_null());
    EXPECT_EQ(j["non_finite"]["test_nan"], 256);
    EXPECT_EQ(j["non_finite"]["reference_nan"], 0);
    // Every metric, ssim included (it used to become "not computed", exit 2), fails its threshold;
    // a higher-is-better metric fails a floor as well.
    for (const char* m : {"mae", "rmse", "max_abs", "flip"})
        EXPECT_EQ(run(q(n) + " " + q(a) + " --metric " + m + " --fail 1e30").code, 1) << m;
    for (const char* m : {"psnr", "ssim"})
        EXPECT_EQ(run(q(a) + " " + q(n) + " --metric " + m + " --fail -1e30").code, 1) << m;
}

TEST_F(CmpCli, OneInfinitePixelIsCountedAndFails) {
    const float inf = std::numeric_limits<float>::infinity();
    fs::path a = writeConstant(dir / "a.exr", 16, 16, 0.5f, 0.5f), b = writeConstant(dir / "b.exr", 16, 16, 0.5f, inf);
    Result r = run(q(a) + " " + q(b) + " --metric mae --fail 1e30 --json " + q(dir / "r.json"));
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    EXPECT_EQ(j["non_finite"]["test_inf"], 1);
    EXPECT_EQ(j["non_finite"]["test_nan"], 0);
    EXPECT_TRUE(j["metrics"]["mae"].is_null());
    // Outside the mask it does not count: the same images with the inf pixel masked out would need
    // object ids; without them every pixel is in the mask, so the count is the whole story here.
    Result same = run(q(a) + " " + q(a) + " --metric mae --fail 0");
    EXPECT_EQ(same.code, 0) << same.err;
}

TEST_F(CmpCli, UnreadablePairGivesTheSameAnswerEveryRun) {
    // Both files fail to decode, in parallel: the message and exit code are the first file's, always.
    std::ofstream(dir / "first.exr") << "not an exr";
    fs::path png = write("real.png", 8, 8, 0.0f);
    fs::copy_file(png, dir / "png_named.exr");
    std::string first;
    const int runs = testutil::kSanitized ? 4 : 12; // each run is a process: several times dearer there
    for (int i = 0; i < runs; ++i) {
        Result r = run(q(dir / "first.exr") + " " + q(dir / "png_named.exr"));
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_EQ(lines(r.err), 1u) << r.err;
        EXPECT_NE(r.err.find("first.exr: cannot read image"), std::string::npos) << r.err;
        if (i == 0) first = r.err;
        EXPECT_EQ(r.err, first) << "run " << i;
    }
    // Two PNGs named .exr, decoded at once: OpenImageIO's fallback to the PNG reader used to fail
    // on some runs ("is not an OpenEXR file", exit 2) and succeed on others.
    fs::copy_file(write("other.png", 8, 8, 0.1f), dir / "other_named.exr");
    for (int i = 0; i < runs; ++i)
        EXPECT_EQ(run(q(dir / "png_named.exr") + " " + q(dir / "other_named.exr") + " --quiet").code, 0) << "run " << i;
}

TEST_F(CmpCli, JsonOnStdout) {
    fs::path a = write("a.exr", 16, 12, 0.0f), b = write("b.exr", 16, 12, 0.1f);
    Result r = run(q(a) + " " + q(b) + " --metric mae --json -");
    EXPECT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out); // the JSON alone, no summary around it
    EXPECT_FALSE(fs::exists(dir / "-"));
    // The same report as --json FILE writes.
    EXPECT_EQ(run(q(a) + " " + q(b) + " --metric mae --json " + q(dir / "r.json")).code, 0);
    EXPECT_EQ(j, nlohmann::json::parse(readFile(dir / "r.json")));
    EXPECT_GT(j["metrics"]["mae"].get<double>(), 0.0);
    // No object.id layers: coverage was not measured, which is null, never a count of 0.
    for (const char* key : {"coverage_mismatch", "coverage_silhouette", "coverage_interior"})
        EXPECT_TRUE(j[key].is_null()) << key << ": " << j[key];
    EXPECT_NE(run(q(a) + " " + q(b) + " --metric mae").out.find("coverage not measured"), std::string::npos);
}

TEST_F(CmpCli, FullStdoutIsExitThree) {
    ASSERT_TRUE(fs::exists("/dev/full")) << "this test needs /dev/full (a Linux character device)";
    fs::path a = write("a.exr", 16, 12, 0.0f), b = write("b.exr", 16, 12, 0.1f);
    std::ofstream(dir / "s.json") << "{}\n";
    for (const std::string& args : {"compare " + q(a) + " " + q(b), "compare " + q(a) + " " + q(b) + " --json -",
                                    "compare " + q(a) + " " + q(b) + " --quiet", "info " + q(dir / "s.json")}) {
        Result r = runTo(dir, args, "/dev/full");
        EXPECT_EQ(r.code, 3) << args << ": " << r.err;
        EXPECT_EQ(lines(r.err), 1u) << r.err;
        EXPECT_NE(r.err.find("shadediff: error: cannot write to standard output"), std::string::npos) << r.err;
    }
    // A comparison that fails and a full stdout: the lost verdict is an environment error too.
    Result failed = runTo(dir, "compare " + q(a) + " " + q(b) + " --metric mae --fail 0.001", "/dev/full");
    EXPECT_EQ(failed.code, 3) << failed.err;
    // Bad input keeps its own code and its one line.
    Result bad = runTo(dir, "info " + q(dir / "missing.json"), "/dev/full");
    EXPECT_EQ(bad.code, 2);
    EXPECT_EQ(lines(bad.err), 1u) << bad.err;
}

namespace {

// An image with R G B, specular.R/G/B and object.id, every value `v`, with `special` at pixel 0 of
// the channel named `at` (its other pixels keep `v`, object ids 1).
fs::path writeLayered(const fs::path& file, float v, const std::string& at, float special) {
    core::Image im;
    im.width = 16;
    im.height = 16;
    im.channels = {"R", "G", "B", "object.id", "specular.R", "specular.G", "specular.B"};
    im.pixels.assign(16 * 16 * im.channels.size(), v);
    for (size_t i = 0; i < 256; ++i) im.pixels[i * im.channels.size() + 3] = 1.0f;
    im.pixels[size_t(im.channelIndex(at))] = special;
    core::writeImage(im, file);
    return file;
}

} // namespace

// The review of issue 12 found these passing: each must fail or be refused.
TEST_F(CmpCli, NanFailsWhateverOutputsAreAsked) {
    const float nan = std::nanf("");
    fs::path a = writeConstant(dir / "a.exr", 16, 16, 0.5f, 0.5f), n = writeConstant(dir / "n.exr", 16, 16, nan, nan);
    // FLIP taken from the heat map (reused when a map is written) used to hide the NaN: PASS.
    for (const char* out : {"--heatmap", "--signed", "--montage"}) {
        Result r = run(q(a) + " " + q(n) + " --metric flip --fail 0.9 " + out + " " + q(dir / "map.png"));
        EXPECT_EQ(r.code, 1) << out << "\n" << r.out << r.err;
        fs::remove(dir / "map.png");
    }
}

TEST_F(CmpCli, NanInTheSpecularLayerMakesItsLossNaN) {
    fs::path a = writeLayered(dir / "a.exr", 0.5f, "specular.R", 0.5f);
    fs::path b = writeLayered(dir / "b.exr", 0.5f, "specular.R", std::nanf(""));
    Result r = run(q(a) + " " + q(b) + " --json " + q(dir / "r.json"));
    EXPECT_NE(r.out.find("the specular layers hold 1 NaN or infinite values"), std::string::npos) << r.out << r.err;
    auto j = nlohmann::json::parse(readFile(dir / "r.json"));
    EXPECT_TRUE(j["specular"]["loss"].is_null()) << j.dump();
}

TEST_F(CmpCli, ObjectIdsThatAreNoIdsAreRefused) {
    fs::path a = writeLayered(dir / "a.exr", 0.5f, "R", 0.5f);
    for (float bad : {std::nanf(""), -1.0f, 1.5f, std::numeric_limits<float>::infinity()}) {
        fs::path b = writeLayered(dir / "b.exr", 0.5f, "object.id", bad);
        Result r = run(q(a) + " " + q(b) + " --mask interior");
        EXPECT_EQ(r.code, 2) << bad << "\n" << r.out << r.err;
        EXPECT_NE(r.err.find("b.exr: object.id holds 1 values that are no object id"), std::string::npos) << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
}

TEST_F(CmpCli, FileSizeLimitOnStdoutIsExitThree) {
    // ulimit -f 0 with stdout a file: the write fails (EFBIG) and is reported, never a silent
    // SIGXFSZ. The limit is set in a subshell whose stderr is a pipe (a pipe has no size limit).
    fs::path a = writeConstant(dir / "a.exr", 16, 16, 0.5f, 0.5f);
    std::string cmd = "(ulimit -f 0; " + q(SHADEDIFF_EXE) + " compare " + q(a) + " " + q(a) + " >" +
                      q(dir / "out.txt") + "; echo \"rc=$?\" >&2) 2>&1 | cat >" + q(dir / "err.txt");
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    std::string err = readFile(dir / "err.txt");
    EXPECT_NE(err.find("cannot write to standard output"), std::string::npos) << err;
    EXPECT_NE(err.find("rc=3"), std::string::npos) << err;
}

TEST_F(CmpCli, BatchJudgesEachEntryAgainstSingleRuns) {
    fs::create_directories(dir / "imgs");
    write("imgs/a.exr", 32, 24, 0.0f, true);
    write("imgs/b.exr", 32, 24, 0.05f, true);
    // Paths relative to the batch file's folder; the entries' conditions, mask and object apply to them alone.
    {
        std::ofstream f(dir / "batch.json");
        f << R"([
  {"name": "same", "reference": "imgs/a.exr", "test": "imgs/a.exr", "fail_on": ["mae > 0"]},
  {"name": "shifted", "reference": "imgs/a.exr", "test": "imgs/b.exr", "fail_on": ["mae > 0.01"]},
  {"name": "left", "reference": "imgs/a.exr", "test": "imgs/b.exr", "object": 1, "mask": "covered",
   "warn_on": ["mae > 0.01"]}
])";
    }
    Result r = run("--batch " + q(dir / "batch.json") + " --json " + q(dir / "b.json") + " --junit " + q(dir / "b.xml"));
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_EQ(lastLine(r.out), "FAIL") << r.out;
    auto j = nlohmann::json::parse(readFile(dir / "b.json"));
    EXPECT_EQ(j["verdict"], "FAIL");
    ASSERT_EQ(j["comparisons"].size(), 3u);
    EXPECT_EQ(j["comparisons"][0]["name"], "same");
    EXPECT_EQ(j["comparisons"][0]["verdict"], "PASS");
    EXPECT_EQ(j["comparisons"][1]["verdict"], "FAIL");
    EXPECT_EQ(j["comparisons"][2]["verdict"], "WARN");
    // Each entry's figures are those of the same comparison run alone.
    Result one = run(q(dir / "imgs/a.exr") + " " + q(dir / "imgs/b.exr") +
                     " --object 1 --mask covered --warn-on 'mae > 0.01' --json " + q(dir / "one.json"));
    EXPECT_EQ(one.code, 0) << one.err;
    auto single = nlohmann::json::parse(readFile(dir / "one.json"));
    EXPECT_EQ(single["metrics"], j["comparisons"][2]["metrics"]);
    EXPECT_EQ(single["pixels"], j["comparisons"][2]["pixels"]);
    EXPECT_EQ(j["comparisons"][2]["pixels"], 16 * 24); // x < 16: object 1
    std::string xml = readFile(dir / "b.xml");
    EXPECT_NE(xml.find("tests=\"3\" failures=\"1\""), std::string::npos) << xml;
    EXPECT_NE(xml.find("compare: shifted"), std::string::npos) << xml;
}

TEST_F(CmpCli, BatchErrorsNameTheFileAndTheEntry) {
    write("a.exr", 16, 16, 0.0f);
    auto batch = [&](const std::string& text) {
        std::ofstream(dir / "bad.json") << text;
        return run("--batch " + q(dir / "bad.json"));
    };
    const std::string file = (dir / "bad.json").string();
    struct Case {
        const char* text;
        const char* message;
    } cases[] = {
        {R"([{"name": "x", "reference": "a.exr"}])", ": entry 1 ('x'): missing key 'test'"},
        {R"([{"name": "x", "reference": "a.exr", "test": "a.exr", "fail_on": ["mae 1"]}])", ": entry 1 ('x'): fail_on 'mae 1': no operator"},
        {R"([{"name": "x", "reference": "a.exr", "test": "a.exr", "colour": 1}])", ": entry 1 ('x'): unknown key 'colour'"},
        {R"([{"name": "x", "reference": "a.exr", "test": "a.exr"}, {"name": "x", "reference": "a.exr", "test": "a.exr"}])",
         ": entry 2 ('x'): the name 'x' is used twice"},
        {R"([{"name": "x", "reference": "a.exr", "test": "gone.exr"}])", ": entry 'x': cannot compare"},
        {R"([{"name": "x", "reference": "a.exr", "test": "a.exr", "object": "ball"}])", ": entry 'x': "},
        {R"({"name": "x"})", ": a batch file is an array"},
        {R"([)", ": invalid JSON"},
    };
    for (const Case& c : cases) {
        Result r = batch(c.text);
        EXPECT_EQ(r.code, 2) << c.text << "\n" << r.err;
        EXPECT_EQ(r.err.find(file + c.message), r.err.find("error: ") + 7) << c.text << "\n" << r.err;
        EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
        EXPECT_TRUE(r.out.empty()) << r.out;
    }
}
