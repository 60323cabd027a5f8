// Image output and input: EXR channel names of the spec, 8-bit encodings, atomic writes, errors.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/image.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

std::set<std::string> listFolder(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.insert(e.path().filename().string());
    return names;
}

// A 3 x 2 frame whose every layer holds values that name their pixel and layer.
core::Frame makeFrame() {
    core::Frame f;
    f.resize(3, 2, glm::vec3(0.05f, 0.1f, 0.2f));
    for (size_t i = 0; i < f.pixelCount(); ++i) {
        float k = float(i);
        f.color[i] = glm::vec4(0.1f * k, 0.2f + k, 3.5f, i % 2 ? 1.0f : 0.0f);
        f.ambient[i] = glm::vec3(1 + k, 2 + k, 3 + k) * 0.01f;
        f.diffuse[i] = glm::vec3(4 + k, 5 + k, 6 + k) * 0.1f;
        f.specular[i] = glm::vec3(7 + k, 8 + k, 9 + k) * 0.5f;
        f.emission[i] = glm::vec3(10 + k, 11 + k, 12 + k);
        f.normal[i] = glm::normalize(glm::vec3(k - 2.5f, 1.0f, -0.5f));
        f.depth[i] = 1.25f + 3 * k;
        f.object[i] = uint32_t(i);
        f.uv[i] = glm::vec2(-0.5f + k, 1.5f - k / 7);
    }
    return f;
}

double srgbEncodeReference(double v) {
    v = std::min(std::max(v, 0.0), 1.0);
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

float byteOf(double encoded) {
    return float(std::lround(encoded * 255.0)) / 255.0f;
}

} // namespace

TEST(Frame, ResizeFillsBackground) {
    core::Frame f;
    f.resize(4, 3, glm::vec3(0.25f, 0.5f, 0.75f));
    ASSERT_EQ(f.pixelCount(), 12u);
    for (size_t i = 0; i < 12; ++i) {
        EXPECT_EQ(f.color[i], glm::vec4(0.25f, 0.5f, 0.75f, 0.0f));
        EXPECT_EQ(f.object[i], 0u);
        EXPECT_EQ(f.depth[i], 0.0f);
        EXPECT_EQ(f.specular[i], glm::vec3(0));
    }
    EXPECT_EQ(f.uv.size(), 12u);
    EXPECT_EQ(f.normal.size(), 12u);
}

TEST(Frame, LayerNamesAsSpecified) {
    const std::vector<std::string> expected = {"color",  "ambient", "diffuse", "specular", "emission",
                                               "normal", "depth",   "object",  "uv"};
    EXPECT_EQ(core::aovNames(), expected);
    core::Frame f = makeFrame();
    core::Image all = core::frameAllLayers(f);
    const std::vector<std::string> channels = {
        "R",          "G",          "B",          "A",          "ambient.R",  "ambient.G",
        "ambient.B",  "diffuse.R",  "diffuse.G",  "diffuse.B",  "specular.R", "specular.G",
        "specular.B", "emission.R", "emission.G", "emission.B", "normal.X",   "normal.Y",
        "normal.Z",   "depth.Z",    "object.id",  "uv.U",       "uv.V"};
    EXPECT_EQ(all.channels, channels);
    EXPECT_EQ(core::frameLayer(f, "uv").channels, (std::vector<std::string>{"uv.U", "uv.V"}));
    EXPECT_EQ(core::frameLayer(f, "depth").channels, (std::vector<std::string>{"depth.Z"}));
    EXPECT_THROW(core::frameLayer(f, "albedo"), core::Error);
}

TEST(WriteFrame, ExrRoundTripEveryChannelAsFloat32) {
    testutil::TempDir dir("image-exr");
    core::Frame f = makeFrame();
    core::writeFrame(f, dir / "all.exr");
    EXPECT_EQ(listFolder(dir), std::set<std::string>{"all.exr"}); // no temporary left behind
    core::Image img = core::readImage(dir / "all.exr");
    EXPECT_EQ(img.format, "openexr");
    EXPECT_EQ(img.bitsPerChannel, 32); // float32, not half
    EXPECT_TRUE(img.linear);
    ASSERT_EQ(img.width, 3);
    ASSERT_EQ(img.height, 2);
    ASSERT_EQ(img.channels.size(), 23u);
    EXPECT_EQ(std::vector<std::string>(img.channels.begin(), img.channels.begin() + 4),
              (std::vector<std::string>{"R", "G", "B", "A"}));
    core::Image expected = core::frameAllLayers(f);
    for (size_t c = 0; c < expected.channels.size(); ++c) {
        int k = img.channelIndex(expected.channels[c]);
        ASSERT_GE(k, 0) << "missing channel " << expected.channels[c];
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 3; ++x)
                EXPECT_EQ(img.at(x, y, k), expected.at(x, y, int(c)))
                    << expected.channels[c] << " " << x << "," << y;
    }
    // Row 0 is the top row: pixel index 4 is (1, 1).
    EXPECT_EQ(img.at(1, 1, img.channelIndex("depth.Z")), 1.25f + 12.0f);
    EXPECT_EQ(img.at(2, 1, img.channelIndex("object.id")), 5.0f);
    // One layer only, with aov.
    core::writeFrame(f, dir / "spec.exr", std::string("specular"));
    core::Image s = core::readImage(dir / "spec.exr");
    EXPECT_EQ(s.channels, (std::vector<std::string>{"specular.R", "specular.G", "specular.B"}));
    EXPECT_EQ(s.at(0, 1, 1), f.specular[3].g);
}

TEST(WriteFrame, PngIsClampedAndSrgbEncoded) {
    testutil::TempDir dir("image-png");
    core::Frame f;
    f.resize(3, 2, glm::vec3(0));
    const float values[6][3] = {{0.0f, 0.001f, 0.0031308f}, {0.01f, 0.2158605f, 0.5f}, {0.75f, 1.0f, 2.0f},
                                {-1.0f, 0.18f, 0.9f},       {0.04f, 0.3f, 0.6f},       {1e-5f, 0.99f, 100.f}};
    for (size_t i = 0; i < 6; ++i)
        f.color[i] = glm::vec4(values[i][0], values[i][1], values[i][2], 1.0f);
    core::writeFrame(f, dir / "c.png");
    core::Image img = core::readImage(dir / "c.png");
    EXPECT_EQ(img.format, "png");
    EXPECT_EQ(img.bitsPerChannel, 8);
    EXPECT_FALSE(img.linear);
    ASSERT_EQ(img.channels.size(), 3u);
    for (int i = 0; i < 6; ++i)
        for (int c = 0; c < 3; ++c)
            EXPECT_FLOAT_EQ(img.at(i % 3, i / 3, c), byteOf(srgbEncodeReference(values[i][c])))
                << i << " " << c;
    // Known bytes: linear 0.2158605 is mid-grey 128, 0.5 is 188, out of range clamps.
    EXPECT_FLOAT_EQ(img.at(1, 0, 1), 128 / 255.0f);
    EXPECT_FLOAT_EQ(img.at(1, 0, 2), 188 / 255.0f);
    EXPECT_FLOAT_EQ(img.at(2, 0, 2), 1.0f);
    EXPECT_FLOAT_EQ(img.at(0, 1, 0), 0.0f);
}

TEST(WriteFrame, PngDataLayers) {
    testutil::TempDir dir("image-pnglayers");
    core::Frame f;
    f.resize(2, 1, glm::vec3(0));
    f.normal[0] = glm::vec3(0, 0, 1);
    f.normal[1] = glm::vec3(-1, 0, 0);
    f.depth[0] = 2.0f;
    f.depth[1] = 8.0f;
    f.object[0] = 0;
    f.object[1] = 4;
    f.uv[0] = glm::vec2(0.25f, 1.0f);
    f.uv[1] = glm::vec2(0.5f, 0.0f);
    f.specular[0] = glm::vec3(0.5f);
    core::writeFrame(f, dir / "n.png", std::string("normal"));
    core::Image n = core::readImage(dir / "n.png");
    EXPECT_FLOAT_EQ(n.at(0, 0, 0), 128 / 255.0f); // 0 -> 0.5, no sRGB curve on data
    EXPECT_FLOAT_EQ(n.at(0, 0, 2), 1.0f);
    EXPECT_FLOAT_EQ(n.at(1, 0, 0), 0.0f);
    core::writeFrame(f, dir / "d.png", std::string("depth"));
    core::Image d = core::readImage(dir / "d.png");
    EXPECT_FLOAT_EQ(d.at(0, 0, 0), 64 / 255.0f); // 2 / 8 = 0.25
    EXPECT_FLOAT_EQ(d.at(1, 0, 0), 1.0f);
    core::writeFrame(f, dir / "o.png", std::string("object"));
    core::Image o = core::readImage(dir / "o.png");
    EXPECT_FLOAT_EQ(o.at(0, 0, 0), 0.0f);
    EXPECT_FLOAT_EQ(o.at(1, 0, 0), 1.0f);
    core::writeFrame(f, dir / "uv.png", std::string("uv"));
    core::Image u = core::readImage(dir / "uv.png");
    EXPECT_FLOAT_EQ(u.at(0, 0, 0), 64 / 255.0f);
    EXPECT_FLOAT_EQ(u.at(0, 0, 1), 1.0f);
    EXPECT_FLOAT_EQ(u.at(0, 0, 2), 0.0f);
    core::writeFrame(f, dir / "s.png", std::string("specular"));
    core::Image s = core::readImage(dir / "s.png");
    EXPECT_FLOAT_EQ(s.at(0, 0, 0), 188 / 255.0f); // colour layers are sRGB-encoded
}

TEST(WriteFrame, FloatTiffHoldsLinearTotal) {
    testutil::TempDir dir("image-tif");
    core::Frame f = makeFrame();
    core::writeFrame(f, dir / "t.tif");
    core::Image t = core::readImage(dir / "t.tif");
    EXPECT_TRUE(t.linear);
    EXPECT_EQ(t.bitsPerChannel, 32);
    ASSERT_EQ(t.channels.size(), 3u);
    EXPECT_EQ(t.at(2, 0, 1), f.color[2].g); // not clamped, not encoded
}

TEST(WriteFrame, BadNamesAreExit2AndCreateNothing) {
    testutil::TempDir dir("image-bad");
    core::Frame f = makeFrame();
    try {
        core::writeFrame(f, dir / "out.xyz");
        FAIL() << "unknown extension accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find((dir / "out.xyz").string()), std::string::npos) << e.what();
    }
    try {
        core::writeFrame(f, dir / "out.png", std::string("albedo"));
        FAIL() << "unknown AOV accepted";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        std::string what = e.what();
        EXPECT_NE(what.find("out.png"), std::string::npos) << what;
        EXPECT_NE(what.find("albedo"), std::string::npos) << what;
    }
    EXPECT_TRUE(listFolder(dir).empty());
}

TEST(WriteFrame, MissingFolderIsExit3NamingIt) {
    testutil::TempDir dir("image-missing");
    fs::path folder = dir / "no" / "such";
    try {
        core::writeFrame(makeFrame(), folder / "out.exr");
        FAIL() << "write into a missing folder succeeded";
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitEnvironment);
        std::string what = e.what();
        EXPECT_NE(what.find(folder.string()), std::string::npos) << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_FALSE(fs::exists(dir / "no"));
    EXPECT_TRUE(listFolder(dir).empty());
}

TEST(WriteAtomically, FailureLeavesTargetAndNoTemporary) {
    testutil::TempDir dir("image-atomic");
    fs::path target = dir / "out.png";
    { std::ofstream(target) << "old"; }
    fs::path seenTmp;
    EXPECT_THROW(core::writeAtomically(target,
                                       [&](const fs::path& tmp) {
                                           seenTmp = tmp;
                                           std::ofstream(tmp) << "partial";
                                           throw core::Error("simulated failure half way");
                                       }),
                 core::Error);
    EXPECT_EQ(seenTmp.parent_path(), dir);  // same folder, so the rename is atomic
    EXPECT_EQ(seenTmp.extension(), ".png"); // the writer sees the real extension
    EXPECT_EQ(listFolder(dir), std::set<std::string>{"out.png"});
    std::ifstream in(target);
    std::string content;
    in >> content;
    EXPECT_EQ(content, "old");
    // A writer that succeeds replaces the target and leaves nothing else.
    core::writeAtomically(target, [](const fs::path& tmp) { std::ofstream(tmp) << "new"; });
    EXPECT_EQ(listFolder(dir), std::set<std::string>{"out.png"});
    std::ifstream in2(target);
    in2 >> content;
    EXPECT_EQ(content, "new");
    // A writer that produces nothing is an error, and the target stays.
    EXPECT_THROW(core::writeAtomically(target, [](const fs::path&) {}), core::Error);
    EXPECT_EQ(listFolder(dir), std::set<std::string>{"out.png"});
}

TEST(CheckNotOverwritingInput, SameFileBySeveralNames) {
    testutil::TempDir dir("image-overwrite");
    fs::path a = dir / "a.exr";
    { std::ofstream(a) << "x"; }
    EXPECT_THROW(core::checkNotOverwritingInput(dir / "." / "a.exr", {dir / "b.exr", a}), core::Error);
    fs::create_symlink(a, dir / "link.exr");
    EXPECT_THROW(core::checkNotOverwritingInput(dir / "link.exr", {a}), core::Error);
    // Neither exists yet: compared as normalized absolute paths.
    EXPECT_THROW(core::checkNotOverwritingInput(dir / "sub" / ".." / "c.png", {dir / "c.png"}), core::Error);
    EXPECT_NO_THROW(core::checkNotOverwritingInput(dir / "d.png", {a, dir / "c.png"}));
    try {
        core::checkNotOverwritingInput(a, {a});
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        EXPECT_NE(std::string(e.what()).find(a.string()), std::string::npos);
    }
}

TEST(ReadImage, MissingAndGarbageFilesAreOneLineErrors) {
    testutil::TempDir dir("image-read");
    fs::path missing = dir / "missing.exr";
    fs::path garbage = dir / "garbage.png";
    fs::path truncated = dir / "truncated.exr";
    { std::ofstream(garbage) << "definitely not a PNG file"; }
    core::writeFrame(makeFrame(), dir / "full.exr");
    {
        std::ifstream full(dir / "full.exr", std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(full)), std::istreambuf_iterator<char>());
        std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    }
    for (const fs::path& p : {missing, garbage, truncated}) {
        testing::internal::CaptureStderr();
        try {
            core::readImage(p);
            ADD_FAILURE() << "read " << p << " without an error";
        } catch (const core::Error& e) {
            std::string what = e.what();
            EXPECT_NE(what.find(p.string()), std::string::npos) << what;
            EXPECT_EQ(what.find('\n'), std::string::npos) << what;
            EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        }
        EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << p; // only our one line reaches the user
    }
}

// The decompression-bomb check refuses only what no compression reaches: a constant 3000 x 3000
// RGB PNG (27 MB of pixels in about 27 KB, zlib near its 1,032:1 limit) is read; the same header
// on a file cut to 1 KB, whose claim exceeds 4,096 pixel bytes per file byte, is refused.
TEST(ReadImage, HighlyCompressedImagesReadAndBombsAreRefused) {
    testutil::TempDir dir("image-bomb");
    core::Image img = testutil::image(3000, 3000, {"R", "G", "B"}, {}, 0.5f);
    core::writeImage(img, dir / "flat.png");
    const auto bytes = fs::file_size(dir / "flat.png");
    EXPECT_GT(27e6 / double(bytes), 500.0) << "the test needs a PNG compressed near zlib's limit";
    core::Image r = core::readImage(dir / "flat.png");
    EXPECT_EQ(r.width, 3000);
    EXPECT_FLOAT_EQ(r.at(2999, 2999, 2), 128 / 255.0f);
    {
        std::ifstream full(dir / "flat.png", std::ios::binary);
        std::string head(1024, '\0');
        full.read(head.data(), std::streamsize(head.size()));
        std::ofstream(dir / "cut.png", std::ios::binary) << head;
    }
    try {
        core::readImage(dir / "cut.png");
        ADD_FAILURE() << "read a 1 KB file claiming 3000 x 3000";
    } catch (const core::Error& e) {
        EXPECT_NE(std::string(e.what()).find("claims 3000 x 3000 x 3 channels"), std::string::npos) << e.what();
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
    }
}

TEST(WriteImage, EightBitValuesAreWrittenAsGiven) {
    testutil::TempDir dir("image-writeimage");
    core::Image img = testutil::image(2, 1, {"R", "G", "B", "A"}, {0.5f, 1.5f, -0.5f, 0.25f, 1.0f, 0.0f, 100 / 255.0f, 0.0f});
    core::writeImage(img, dir / "w.png");
    core::Image r = core::readImage(dir / "w.png");
    ASSERT_EQ(r.channels.size(), 4u);
    EXPECT_FLOAT_EQ(r.at(0, 0, 0), 128 / 255.0f); // round(127.5) = 128, no transfer function
    EXPECT_FLOAT_EQ(r.at(0, 0, 1), 1.0f);
    EXPECT_FLOAT_EQ(r.at(0, 0, 2), 0.0f);
    EXPECT_FLOAT_EQ(r.at(0, 0, 3), 64 / 255.0f);
    EXPECT_FLOAT_EQ(r.at(1, 0, 0), 1.0f); // colour kept where alpha is 0 (never premultiplied)
    EXPECT_FLOAT_EQ(r.at(1, 0, 2), 100 / 255.0f);
    EXPECT_THROW(core::writeImage(img, dir / "w.gif2"), core::Error);
}

TEST(WriteFrame, EveryListedExtensionWritesAReadableFile) {
    testutil::TempDir dir("image-formats");
    core::Frame f = makeFrame();
    for (const char* ext :
         {".exr", ".tif", ".tiff", ".hdr", ".png", ".jpg", ".jpeg", ".bmp", ".tga", ".ppm", ".PNG"}) {
        fs::path p = dir / (std::string("out") + ext);
        core::writeFrame(f, p);
        core::Image r = core::readImage(p);
        EXPECT_EQ(r.width, 3) << ext;
        EXPECT_EQ(r.height, 2) << ext;
        EXPECT_GE(r.channels.size(), 3u) << ext;
        const std::string e = ext;
        const bool isFloat = e == ".exr" || e == ".tif" || e == ".tiff" || e == ".hdr";
        EXPECT_EQ(r.linear, isFloat) << ext;
        EXPECT_EQ(r.bitsPerChannel, isFloat ? 32 : 8) << ext;
        // Total green of pixel (2, 0) is 2.2: kept in float formats (RGBE rounds it), clamped in 8-bit ones.
        if (isFloat) {
            EXPECT_NEAR(r.at(2, 0, 1), 2.2f, 0.02f) << ext;
        } else if (r.format != "jpeg") {
            EXPECT_EQ(r.at(2, 0, 1), 1.0f) << ext;
        }
    }
}

// ---- issue 12: only the channels asked for are read (a 64-channel EXR needs no 64-channel buffer),
// with every value where it belongs.
TEST(ReadImage, SelectorReadsOnlyTheChosenChannels) {
    testutil::TempDir dir("image-select");
    core::Image im;
    im.width = 5;
    im.height = 3;
    for (int c = 0; c < 64; ++c) im.channels.push_back(c < 3 ? std::string(1, "RGB"[c]) : "extra.c" + std::to_string(c));
    // EXR stores channels sorted by name; values name their pixel and channel, so any mix-up shows.
    for (int y = 0; y < im.height; ++y)
        for (int x = 0; x < im.width; ++x)
            for (int c = 0; c < 64; ++c) im.pixels.push_back(float(1000 * c + 10 * y + x));
    core::writeImage(im, dir / "wide.exr");
    int asked = 0;
    core::Image all = core::readImage(dir / "wide.exr");
    ASSERT_EQ(all.channels.size(), 64u);
    core::Image rgb = core::readImage(dir / "wide.exr", [&](const std::vector<std::string>& names) {
        ++asked;
        std::vector<int> keep;
        for (size_t i = 0; i < names.size(); ++i)
            if (names[i] == "R" || names[i] == "B" || names[i] == "extra.c63") keep.push_back(int(i));
        return keep;
    });
    EXPECT_EQ(asked, 1);
    ASSERT_EQ(rgb.channels.size(), 3u);
    ASSERT_EQ(rgb.pixels.size(), size_t(5 * 3 * 3));
    for (size_t k = 0; k < 3; ++k) {
        int source = rgb.channels[k] == "R" ? 0 : rgb.channels[k] == "B" ? 2 : 63;
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 5; ++x)
                EXPECT_EQ(rgb.at(x, y, int(k)), float(1000 * source + 10 * y + x)) << rgb.channels[k];
    }
}
