#pragma once
// Small helpers shared by tests of every folder (no GL, no renderer): a temporary folder, shell-quoting
// a path, reading a whole file, counting lines, the message of the usage error a call throws, and an
// image built in place and an ambient light.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <glm/glm.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"

namespace testutil {

// True in a build with AddressSanitizer (CI's second pass of the suite, docs/hardening.md): tests
// that repeat a check or render big images to catch a race or a moment use fewer rounds and
// smaller images there, where what is checked is memory and every process costs several times more.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// A fresh empty folder under the system temp folder, removed by the destructor (also when an
// assertion ends the test early). Usable as its path.
struct TempDir {
    std::filesystem::path path;
    explicit TempDir(const std::string& name) {
        path = std::filesystem::temp_directory_path() / ("shadediff_" + name + "_" + std::to_string(::getpid()));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    operator const std::filesystem::path&() const { return path; }
    std::filesystem::path operator/(const std::string& f) const { return path / f; }
};

// Single-quoted for the shell (built with append: GCC 12 -Wrestrict misfires on "'" + s + "'").
inline std::string q(const std::filesystem::path& p) {
    std::string s = "'";
    s.append(p.string());
    s.push_back('\'');
    return s;
}

// The whole file as bytes ("" when it cannot be opened).
inline std::string readFile(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline size_t lineCount(const std::string& s) {
    size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

// The message of the core::Error that call() throws, checked to be a usage error (exit code 2);
// "" when it throws nothing.
template <class F> std::string usageErrorOf(F&& call) {
    try {
        call();
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), 2);
        return e.what();
    }
    return "";
}

// A width x height image with these channels and pixels (interleaved, row 0 = top); `pixels` empty:
// every value `fill`.
inline core::Image image(int width, int height, std::vector<std::string> channels, std::vector<float> pixels = {},
                         float fill = 0.0f) {
    core::Image im;
    im.width = width;
    im.height = height;
    im.channels = std::move(channels);
    if (pixels.empty()) pixels.assign(size_t(width) * size_t(height) * im.channels.size(), fill);
    im.pixels = std::move(pixels);
    return im;
}

inline core::Light ambientLight(glm::vec3 c) {
    core::Light l;
    l.type = core::LightType::Ambient;
    l.color = c;
    return l;
}

} // namespace testutil
