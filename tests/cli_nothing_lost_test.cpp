// Nothing lost: a `shadediff ray` killed at any moment never leaves a truncated output, an existing
// output is replaced only by a complete new one, and a write that fails leaves no file behind.
// The renders are made big enough (2048 x 2048, 16 samples per pixel) that the kill lands while
// the process is still working; each test checks that it did, rather than assuming it.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/image.h"
#include "process_support.h"

namespace fs = std::filesystem;

namespace {

constexpr int kSize = 2048; // pixels per side: long enough to render and to encode
constexpr const char* kOldBytes = "the previous output, which must survive\n";

const char* kScene = R"({
  "image": { "width": 64, "height": 64 },
  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.6, 0.3, 0.2], "specular": [1, 1, 1], "shininess": 40 } },
  "lights": [ { "type": "ambient", "color": [0.1, 0.1, 0.1] },
              { "type": "point", "position": [2, 2, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1.2, "segments": 256, "rings": 128, "material": "m" } ]
})";

std::string readFile(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void writeFile(const fs::path& file, const std::string& text) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << text;
    ASSERT_TRUE(out.good()) << file;
}

// A fresh folder per test: `in` holds the scene and the child's stderr, `out` only the output.
struct Folders {
    fs::path root, in, out;
    Folders() {
        std::string tmpl = (fs::temp_directory_path() / "shadediff-nothing-lost-XXXXXX").string();
        if (!mkdtemp(tmpl.data())) std::abort();
        root = tmpl;
        in = root / "in";
        out = root / "out";
        fs::create_directories(in);
        fs::create_directories(out);
        writeFile(in / "scene.json", kScene);
    }
    ~Folders() {
        std::error_code ec;
        fs::remove_all(root, ec);
    }
    // Every entry of the output folder except `keep`.
    std::vector<std::string> others(const std::string& keep) const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(out))
            if (e.path().filename() != keep) names.push_back(e.path().filename().string());
        return names;
    }
};

struct Limits {
    rlim_t fileSize = RLIM_INFINITY; // bytes one file may grow to (RLIMIT_FSIZE)
};

// Starts `shadediff ray scene -o output ...` with stderr to in/stderr.txt.
pid_t startRay(const Folders& f, const fs::path& output, const Limits& limits = {}) {
    testproc::Options o;
    o.args = {SHADEDIFF_EXE, "ray", (f.in / "scene.json").string(), "-o", output.string(),
              "--width", std::to_string(kSize), "--height", std::to_string(kSize),
              "--spp", "16"};
    o.log = (f.in / "stderr.txt").string();
    o.redirect = testproc::Redirect::StderrOnly;
    if (limits.fileSize != RLIM_INFINITY) {
        // A full disk in miniature: writes past the limit fail with EFBIG instead of killing.
        o.ignoredSignals = {SIGXFSZ};
        o.limits = {{RLIMIT_FSIZE, limits.fileSize}};
    }
    return testproc::start(o);
}

// CPU seconds (user + system) the process has used so far, from /proc/PID/stat.
double cpuSeconds(pid_t pid) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
    size_t close = text.rfind(')');
    if (close == std::string::npos) return 0;
    std::istringstream rest(text.substr(close + 2));
    std::string field;
    unsigned long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; ++i) {
        if (i == 14) utime = std::stoul(field);
        if (i == 15) stime = std::stoul(field);
    }
    return double(utime + stime) / double(sysconf(_SC_CLK_TCK));
}

// Polls (every millisecond, with a generous deadline that only guards against a stuck child)
// until `ready` holds or the child exits. Returns true when `ready` held with the child alive.
template <class Pred> bool waitUntil(pid_t pid, int& status, Pred ready) {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(10);
    while (std::chrono::steady_clock::now() < deadline) {
        if (auto ended = testproc::poll(pid)) {
            status = *ended;
            return false;
        }
        if (ready()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
}

} // namespace

// Killed while rendering (well after start-up, before any output file exists): the old output is
// untouched, byte for byte.
TEST(NothingLost, KillDuringRenderKeepsTheOldOutput) {
    Folders f;
    const fs::path target = f.out / "image.png";
    writeFile(target, kOldBytes);
    pid_t pid = startRay(f, target);
    int status = 0;
    bool killedInRender = waitUntil(pid, status, [&] { return cpuSeconds(pid) >= 1.0 && f.others("image.png").empty(); });
    if (killedInRender) {
        kill(pid, SIGKILL);
        status = testproc::wait(pid);
    }
    ASSERT_TRUE(killedInRender) << "the render ended before it was killed (exit status " << status
                                << "; stderr: " << readFile(f.in / "stderr.txt") << ")";
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    EXPECT_EQ(readFile(target), kOldBytes);
}

// Killed the moment the temporary file appears (mid-encode): the target is either still the old
// file or, if the rename won the race, the complete new image; never a truncated one.
TEST(NothingLost, KillDuringWriteNeverTruncatesTheTarget) {
    Folders f;
    const fs::path target = f.out / "image.png";
    writeFile(target, kOldBytes);
    pid_t pid = startRay(f, target);
    int status = 0;
    std::vector<std::string> temps;
    bool sawTemp = waitUntil(pid, status, [&] {
        temps = f.others("image.png");
        return !temps.empty();
    });
    if (sawTemp) {
        kill(pid, SIGKILL);
        status = testproc::wait(pid);
    }
    ASSERT_TRUE(sawTemp) << "no temporary file appeared in the output folder before the process ended "
                            "(exit status " << status << "; stderr: " << readFile(f.in / "stderr.txt") << ")";
    // The temporary file sits next to the target (same folder, so the rename is atomic).
    EXPECT_EQ(temps.size(), 1u);
    std::string now = readFile(target);
    if (now != kOldBytes) {
        core::Image image = core::readImage(target); // throws on a truncated file
        EXPECT_EQ(image.width, kSize);
        EXPECT_EQ(image.height, kSize);
    }
    // With SIGKILL the temporary file may stay; it never has the target's name.
    for (const auto& name : f.others("image.png")) EXPECT_NE(name, "image.png");
}

// A write that fails part-way (the file-size limit stands in for a full disk) leaves no target
// and no temporary file, and exits 3 (an environment problem) with one line on stderr.
TEST(NothingLost, FailingWriteLeavesNoFile) {
    Folders f;
    const fs::path target = f.out / "new.png";
    Limits limits;
    limits.fileSize = 64 * 1024; // the PNG of a 2048^2 render is far bigger
    pid_t pid = startRay(f, target, limits);
    int status = testproc::wait(pid);
    std::string err = readFile(f.in / "stderr.txt");
    ASSERT_TRUE(WIFEXITED(status)) << "not a clean exit; stderr: " << err;
    EXPECT_EQ(WEXITSTATUS(status), 3) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find("new.png"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(target));
    EXPECT_TRUE(f.others("new.png").empty()) << "left " << f.others("new.png").front();
}

// The same failure with an output already there: the old file is kept as it was.
TEST(NothingLost, FailingWriteKeepsTheOldOutput) {
    Folders f;
    const fs::path target = f.out / "image.png";
    writeFile(target, kOldBytes);
    Limits limits;
    limits.fileSize = 64 * 1024;
    pid_t pid = startRay(f, target, limits);
    int status = testproc::wait(pid);
    std::string err = readFile(f.in / "stderr.txt");
    ASSERT_TRUE(WIFEXITED(status)) << "not a clean exit; stderr: " << err;
    EXPECT_EQ(WEXITSTATUS(status), 3) << err;
    EXPECT_EQ(readFile(target), kOldBytes);
    EXPECT_TRUE(f.others("image.png").empty()) << "left " << f.others("image.png").front();
}

// The output path naming the scene itself is refused before anything is written.
TEST(NothingLost, OutputOverTheSceneIsRefused) {
    Folders f;
    const fs::path scene = f.out / "scene.png"; // a scene file whose name looks like an output
    writeFile(scene, kScene);
    std::string cmd = std::string(SHADEDIFF_EXE) + " ray " + scene.string() + " -o " + scene.string() +
                      " 2>" + (f.in / "stderr.txt").string();
    int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    EXPECT_EQ(readFile(scene), kScene);
    EXPECT_TRUE(f.others("scene.png").empty());
}
