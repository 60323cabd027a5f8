// Nothing lost: a `shadediff ray` killed at any moment never leaves a truncated output, an existing
// output is replaced only by a complete new one, and a write that fails leaves no file behind.
// The renders are made big enough (1024 x 1024; 16 samples per pixel where the kill must land in
// the render, one where it must land in the encode) that the kill lands while the process is
// still working; each test checks that it did, rather than assuming it.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <map>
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
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using testutil::readFile;

constexpr int kSize = 1024; // pixels per side: long enough to render and to encode
constexpr const char* kOldBytes = "the previous output, which must survive\n";

const char* kScene = R"({
  "image": { "width": 64, "height": 64 },
  "camera": { "eye": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fovy": 40 },
  "materials": { "m": { "diffuse": [0.6, 0.3, 0.2], "specular": [1, 1, 1], "shininess": 40 } },
  "lights": [ { "type": "ambient", "color": [0.1, 0.1, 0.1] },
              { "type": "point", "position": [2, 2, 3], "color": [1, 1, 1] } ],
  "objects": [ { "shape": "sphere", "radius": 1.2, "segments": 256, "rings": 128, "material": "m" } ]
})";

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
// One sample per pixel unless asked: most tests need a long encode, not a long render (under the
// sanitizers 16 samples of 2048^2 pixels took minutes).
pid_t startRay(const Folders& f, const fs::path& output, const Limits& limits = {}, int spp = 1, int size = kSize) {
    testproc::Options o;
    o.args = {SHADEDIFF_EXE, "ray", (f.in / "scene.json").string(), "-o", output.string(),
              "--width", std::to_string(size), "--height", std::to_string(size),
              "--spp", std::to_string(spp)};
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
    pid_t pid = startRay(f, target, {}, 16); // a render long enough to be caught in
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
    limits.fileSize = 64 * 1024; // the PNG of a 1024^2 render is far bigger (about 150 KB)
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

// ---- issue 12: signals, staged folders, several outputs, no hooks ----------------------------

namespace {

// Runs the executable to the end with `args`, stderr to in/stderr.txt; returns the wait status.
int runShadediff(const Folders& f, const std::vector<std::string>& args, const Limits& limits = {},
                 const std::vector<std::pair<std::string, std::string>>& env = {}) {
    testproc::Options o;
    o.args = {SHADEDIFF_EXE};
    o.args.insert(o.args.end(), args.begin(), args.end());
    o.log = (f.in / "stderr.txt").string();
    o.redirect = testproc::Redirect::StderrOnly;
    o.env = env;
    if (limits.fileSize != RLIM_INFINITY) o.limits = {{RLIMIT_FSIZE, limits.fileSize}}; // SIGXFSZ: the program's own
    return testproc::wait(testproc::start(o));
}

// Every entry of a folder, recursively, hidden ones included.
std::vector<std::string> entries(const fs::path& dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec)) names.push_back(fs::relative(e.path(), dir).string());
    std::sort(names.begin(), names.end());
    return names;
}

// A results folder with two stored jobs (what a `bench --shard` run leaves), written by hand.
void writeShard(const fs::path& dir) {
    fs::create_directories(dir / "jobs");
    for (int i = 0; i < 2; ++i) {
        std::string id = "ball-" + std::to_string(i) + "-0000000" + std::to_string(i);
        std::string rows;
        for (const char* mode : {"flat", "gouraud", "phong"})
            rows += std::string(rows.empty() ? "" : ",") + R"({ "sweep": "ball", "job": ")" + id + R"(", "mode": ")" +
                    mode + R"(", "rmse": 0.)" + std::to_string(i + 1) + R"(, "note": ")" + std::string(3000, 'x') + "\" }";
        writeFile(dir / "jobs" / (id + ".json"), R"({ "format": "shadediff-bench-job-1", "id": ")" + id +
                                                     R"(", "index": )" + std::to_string(i) + R"(, "rows": [)" + rows + "] }\n");
    }
    writeFile(dir / "manifest.json", R"({ "format": "shadediff-bench-manifest-1", "suite": "s", "jobs": ["ball-0-00000000", "ball-1-00000001"] })");
}

} // namespace

// SIGINT, SIGTERM or SIGHUP the moment the temporary file appears (mid-encode): the process dies by
// that signal, its temporary file is gone, and the old output is still there, byte for byte.
TEST(NothingLost, SignalDuringWriteRemovesTheTemporary) {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        SCOPED_TRACE(strsignal(sig));
        Folders f;
        // A float EXR of 1024^2 x 23 layers, a long encode (512^2 under the sanitizers, where the
        // render before it is the slow part and the encode, in uninstrumented OpenEXR, still takes
        // many times the 1 ms this test polls at).
        const fs::path target = f.out / "image.exr";
        writeFile(target, kOldBytes);
        pid_t pid = startRay(f, target, {}, 1, testutil::kSanitized ? 512 : kSize);
        int status = 0;
        bool sawTemp = waitUntil(pid, status, [&] { return !f.others("image.exr").empty(); });
        if (sawTemp) {
            kill(pid, sig);
            status = testproc::wait(pid);
        }
        ASSERT_TRUE(sawTemp) << "no temporary file appeared before the process ended (status " << status << ")";
        if (WIFSIGNALED(status)) {
            EXPECT_EQ(WTERMSIG(status), sig);
            EXPECT_EQ(readFile(target), kOldBytes);
        } else {
            EXPECT_EQ(WEXITSTATUS(status), 0) << readFile(f.in / "stderr.txt"); // the rename won the race
        }
        EXPECT_TRUE(f.others("image.exr").empty()) << "left " << f.others("image.exr").front();
    }
}

// `diff` into a new folder, interrupted (SIGINT while rendering, SIGTERM once its staging folder
// appears) or failing part-way (the file-size limit): the folder does not appear at all, and no
// staging folder is left beside it.
TEST(NothingLost, InterruptedDiffLeavesNoFolder) {
    struct Case {
        const char* name;
        int sig;           // 0: no signal, a failing write instead
        bool whenStaging;  // the signal once the staging folder exists (else during the render)
    };
    for (const Case c : {Case{"SIGINT while rendering", SIGINT, false}, Case{"SIGTERM while writing", SIGTERM, true},
                         Case{"full disk", 0, false}}) {
        SCOPED_TRACE(c.name);
        Folders f;
        const fs::path report = f.out / "report";
        testproc::Options o;
        // Rendering is caught at 64 samples of 512^2; writing and the full disk need only a report
        // worth writing, smaller under the sanitizers (every stage there is several times slower).
        const bool killInRender = c.sig && !c.whenStaging;
        const std::string side = killInRender || !testutil::kSanitized ? "512" : "192";
        o.args = {SHADEDIFF_EXE, "diff", (f.in / "scene.json").string(), "--out", report.string(),
                  "--width", side, "--height", side, "--spp", killInRender ? "64" : "1"};
        o.log = (f.in / "stderr.txt").string();
        o.redirect = testproc::Redirect::StderrOnly;
        if (!c.sig) o.limits = {{RLIMIT_FSIZE, 16 * 1024}};
        pid_t pid = testproc::start(o);
        int status = 0;
        if (c.sig) {
            bool ready = waitUntil(pid, status, [&] {
                return c.whenStaging ? !f.others("").empty() : cpuSeconds(pid) >= 0.5;
            });
            ASSERT_TRUE(ready) << "the diff ended before the signal: " << readFile(f.in / "stderr.txt");
            kill(pid, c.sig);
        }
        status = testproc::wait(pid);
        std::string err = readFile(f.in / "stderr.txt");
        if (c.sig) {
            if (WIFSIGNALED(status)) EXPECT_EQ(WTERMSIG(status), c.sig);
            else EXPECT_EQ(WEXITSTATUS(status), 0) << err; // finished just before the signal
        } else {
            ASSERT_TRUE(WIFEXITED(status)) << err;
            EXPECT_EQ(WEXITSTATUS(status), 3) << err;
        }
        if (fs::exists(report)) {
            EXPECT_TRUE(WIFEXITED(status)) << "a killed diff left its folder";
            EXPECT_TRUE(fs::is_regular_file(report / "report.html")); // complete, then
        }
        for (const auto& name : f.others("report")) ADD_FAILURE() << "left " << name << " beside the report";
    }
}

// `diff` over an existing report that fails part-way: the old report is kept, file for file.
TEST(NothingLost, FailingDiffKeepsTheOldReport) {
    Folders f;
    const fs::path report = f.out / "report";
    ASSERT_EQ(runShadediff(f, {"diff", (f.in / "scene.json").string(), "--out", report.string(), "--width", "64",
                                "--height", "64"}),
              0)
        << readFile(f.in / "stderr.txt");
    const auto before = entries(report);
    const std::string json = readFile(report / "report.json");
    Limits limits;
    limits.fileSize = 4 * 1024;
    int status = runShadediff(f, {"diff", (f.in / "scene.json").string(), "--out", report.string(), "--width", "300",
                                  "--height", "300"},
                              limits);
    std::string err = readFile(f.in / "stderr.txt");
    ASSERT_TRUE(WIFEXITED(status)) << err;
    EXPECT_EQ(WEXITSTATUS(status), 3) << err;
    EXPECT_NE(err.find("shadediff: error: "), std::string::npos) << err;
    EXPECT_EQ(entries(report), before);
    EXPECT_EQ(readFile(report / "report.json"), json);
}

// A link planted where the old write-test probe was (and where a report file goes) is never
// followed: the file it points to is unchanged.
TEST(NothingLost, DiffFollowsNoPlantedLink) {
    Folders f;
    const fs::path victim = f.in / "precious.txt";
    writeFile(victim, kOldBytes);
    fs::create_directories(f.out / "report");
    fs::create_symlink(victim, f.out / "report" / ".shadediff-write-test");
    fs::create_symlink(victim, f.out / "report" / "report.json");
    ASSERT_EQ(runShadediff(f, {"diff", (f.in / "scene.json").string(), "--out", (f.out / "report").string(),
                                "--width", "32", "--height", "32"}),
              0)
        << readFile(f.in / "stderr.txt");
    EXPECT_EQ(readFile(victim), kOldBytes);
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(f.out / "report" / "report.json"))); // replaced the link
}

// `bench merge` into a new folder that fails part-way leaves no folder; into one of the merged
// folders is refused before anything is written; a manifest that is a FIFO is refused, no hang.
TEST(NothingLost, BenchMergeIsAllOrNothing) {
    Folders f;
    writeShard(f.in / "shard");
    Limits limits;
    limits.fileSize = 8 * 1024; // each job file is about 9 KiB: the first copy fails
    const fs::path merged = f.out / "merged";
    int status = runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", merged.string()}, limits);
    std::string err = readFile(f.in / "stderr.txt");
    ASSERT_TRUE(WIFEXITED(status)) << err;
    EXPECT_EQ(WEXITSTATUS(status), 3) << err;
    EXPECT_FALSE(fs::exists(merged));
    EXPECT_TRUE(entries(f.out).empty()) << "left " << entries(f.out).front();

    // The same merge with room: the folder appears, complete.
    ASSERT_EQ(runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", merged.string()}), 0)
        << readFile(f.in / "stderr.txt");
    for (const char* file : {"manifest.json", "results.csv", "results.json", "report.html", "jobs/ball-0-00000000.json"})
        EXPECT_TRUE(fs::is_regular_file(merged / file)) << file;

    const auto shardBefore = entries(f.in / "shard");
    status = runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", (f.in / "shard").string()});
    EXPECT_EQ(testproc::exitCode(status), 2) << readFile(f.in / "stderr.txt");
    EXPECT_EQ(entries(f.in / "shard"), shardBefore);

    fs::remove(f.in / "shard" / "manifest.json");
    ASSERT_EQ(mkfifo((f.in / "shard" / "manifest.json").c_str(), 0644), 0);
    status = runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", (f.out / "m2").string()});
    err = readFile(f.in / "stderr.txt");
    EXPECT_EQ(testproc::exitCode(status), 2) << err;
    EXPECT_NE(err.find("FIFO"), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(f.out / "m2"));
}

namespace {

// A results folder of `jobs` stored jobs, each with a one-render images/<id>/ (4 files a job):
// enough files that a merge's staging folder outgrows the signal handler's table of paths.
void writeShardWithImages(const fs::path& dir, int jobs) {
    fs::create_directories(dir / "jobs");
    std::string ids;
    for (int i = 0; i < jobs; ++i) {
        const std::string id = "ball-" + std::to_string(1000 + i);
        writeFile(dir / "jobs" / (id + ".json"), R"({ "format": "shadediff-bench-job-1", "id": ")" + id + R"(", "index": )" +
                                                     std::to_string(i) + R"(, "rows": [{ "sweep": "ball", "job": ")" + id +
                                                     R"(", "mode": "phong", "rmse": 0.1 }] })");
        const fs::path images = dir / "images" / id;
        fs::create_directories(images);
        writeFile(images / "images.json", R"({ "format": "shadediff-bench-images-1", "width": 8, "height": 6,
          "objects": ["ball"], "renders": [{ "name": "reference" }] })");
        writeFile(images / "reference.png", std::string(64, 'p'));
        writeFile(images / "data.js", "// planes\n");
        ids += std::string(ids.empty() ? "" : ", ") + "\"" + id + "\"";
    }
    writeFile(dir / "manifest.json", R"({ "format": "shadediff-bench-manifest-1", "suite": "s", "jobs": [)" + ids + "] }");
}

// Regular files under `dir`, recursively.
size_t filesUnder(const fs::path& dir) {
    size_t n = 0;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
        if (it->is_regular_file(ec)) ++n;
    return n;
}

} // namespace

// `bench merge` stopped by SIGINT or SIGTERM once its staging folder holds more files than the
// signal handler has slots (512) leaves no staging folder; one stopped by SIGKILL leaves it, and
// the next merge into the same --out removes it, while staging folders it cannot prove abandoned
// (no mark, another host's, another boot's, a live process's) stay untouched. The output's name
// has a dot, so its staging folders' names end in its extension (.merged.v2.tmp-PID-N.v2).
TEST(NothingLost, InterruptedBenchMergeLeavesNoStagingFolder) {
    Folders f;
    writeShardWithImages(f.in / "shard", 200); // 800 files: past the 520th, hundreds are still to write
    const fs::path merged = f.out / "merged.v2";
    auto startMerge = [&] {
        testproc::Options o;
        o.args = {SHADEDIFF_EXE, "bench", "merge", (f.in / "shard").string(), "--out", merged.string()};
        o.log = (f.in / "stderr.txt").string();
        o.redirect = testproc::Redirect::StderrOnly;
        return testproc::start(o);
    };
    std::string staging; // the SIGKILLed merge's
    for (int sig : {SIGINT, SIGTERM, SIGKILL}) {
        SCOPED_TRACE(strsignal(sig));
        pid_t pid = startMerge();
        int status = 0;
        // Past the 512 slots: 130 jobs staged are 520 files (each job's 3 images, then its job file).
        // SIGKILL once a job is staged: the staging folder's mark is written by then.
        const size_t jobs = sig == SIGKILL ? 1 : 130;
        bool ready = waitUntil(pid, status, [&] {
            auto names = f.others("");
            return names.size() == 1 && filesUnder(f.out / names[0] / "jobs") >= jobs;
        });
        ASSERT_TRUE(ready) << "the merge ended before the signal: " << readFile(f.in / "stderr.txt");
        kill(pid, sig);
        status = testproc::wait(pid);
        ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "status " << status;
        EXPECT_FALSE(fs::exists(merged));
        if (sig != SIGKILL) {
            EXPECT_TRUE(entries(f.out).empty()) << "left " << entries(f.out).front();
        } else {
            ASSERT_EQ(f.others("").size(), 1u);
            staging = f.others("").front();
        }
    }
    const std::string prefix = ".merged.v2.tmp-";
    ASSERT_EQ(staging.rfind(prefix, 0), 0u) << staging;
    ASSERT_EQ(staging.substr(staging.size() - 3), ".v2") << staging;
    const std::string deadPid = staging.substr(prefix.size(), staging.find('-', prefix.size()) - prefix.size());
    // Look-alikes the next merge cannot prove abandoned: no mark; another host's mark; another
    // boot's (another machine of the same name, on a shared file system); the mark of a process that
    // still runs (this test); a link to a folder. They are left as they are.
    const std::string self = std::to_string(::getpid());
    const std::string mark = readFile(f.out / staging / ".shadediff-staging");
    const size_t line1 = mark.find('\n');
    ASSERT_NE(line1, std::string::npos) << "the killed merge's staging folder has no mark";
    std::string live = mark.substr(0, line1 + 1);
    {
        std::istringstream in(mark.substr(line1 + 1));
        std::string boot, ns;
        std::getline(in, boot);
        std::getline(in, ns);
        std::ifstream stat("/proc/self/stat");
        std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
        std::istringstream rest(text.substr(text.rfind(')') + 2));
        std::string field, start;
        for (int i = 3; i <= 22 && rest >> field; ++i) start = field;
        live += boot + "\n" + ns + "\n" + self + "\n" + start + "\n";
    }
    const size_t line2 = mark.find('\n', line1 + 1);
    const std::map<std::string, std::string> keep = {
        {prefix + self + "-7.v2", live},
        {prefix + "1-7.v2", ""},
        {prefix + deadPid + "-8.v2", "another-host" + mark.substr(line1)},
        {prefix + deadPid + "-9.v2", mark.substr(0, line1 + 1) + "another-boot" + mark.substr(line2)}};
    for (const auto& [name, text] : keep) {
        fs::create_directories(f.out / name);
        writeFile(f.out / name / "kept.txt", "not the merge's\n");
        if (!text.empty()) writeFile(f.out / name / ".shadediff-staging", text);
    }
    fs::create_directories(f.in / "target");
    writeFile(f.in / "target" / ".shadediff-staging", mark);
    fs::create_directory_symlink(f.in / "target", f.out / (prefix + "2-7.v2"));

    ASSERT_EQ(runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", merged.string()}), 0)
        << readFile(f.in / "stderr.txt");
    const std::string err = readFile(f.in / "stderr.txt");
    EXPECT_NE(err.find("removed " + (f.out / staging).string() + ", the staging folder of an interrupted run"),
              std::string::npos) << err;
    EXPECT_FALSE(fs::exists(fs::symlink_status(f.out / staging)));
    for (const auto& [name, text] : keep) EXPECT_EQ(readFile(f.out / name / "kept.txt"), "not the merge's\n") << name;
    EXPECT_TRUE(fs::is_symlink(f.out / (prefix + "2-7.v2")));
    EXPECT_EQ(readFile(f.in / "target" / ".shadediff-staging"), mark);
    EXPECT_TRUE(fs::is_regular_file(merged / "report.html"));
    EXPECT_EQ(filesUnder(merged / "images"), 600u);
    EXPECT_FALSE(fs::exists(merged / ".shadediff-staging")) << "the staging mark went into the output";
}

// A staging folder of a process that is gone, which the next command was given an input from (a
// user recovering what a killed run had staged), is kept: the clean-up never removes an input.
TEST(NothingLost, AbandonedStagingFolderHoldingAnInputIsKept) {
    Folders f;
    // The mark of a process of this host, boot and PID namespace that is not running (PID 1's start
    // time is not 1 tick after boot on any running system: the mark names a process gone).
    auto line = [](const char* file) {
        std::ifstream in(file);
        std::string l;
        std::getline(in, l);
        return l;
    };
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    char ns[64] = {};
    ASSERT_GT(readlink("/proc/self/ns/pid", ns, sizeof ns - 1), 0);
    const fs::path leftover = f.out / ".dd.tmp-1-0";
    fs::create_directories(leftover);
    writeFile(leftover / ".shadediff-staging", std::string(host) + "\n" + line("/proc/sys/kernel/random/boot_id") +
                                                   "\n" + ns + "\n1\n1\n");
    writeFile(leftover / "scene.json", kScene);
    ASSERT_EQ(runShadediff(f, {"diff", (leftover / "scene.json").string(), "--out", (f.out / "dd").string(),
                               "--width", "16", "--height", "12", "--no-ray-phong"}),
              0)
        << readFile(f.in / "stderr.txt");
    EXPECT_EQ(readFile(leftover / "scene.json"), kScene) << "the input was removed with its folder";
    EXPECT_TRUE(fs::exists(f.out / "dd" / "report.html"));
    // The same leftover without the input in it is provably abandoned: the next diff removes it.
    fs::remove(leftover / "scene.json");
    fs::remove_all(f.out / "dd");
    ASSERT_EQ(runShadediff(f, {"diff", (f.in / "scene.json").string(), "--out", (f.out / "dd").string(),
                               "--width", "16", "--height", "12", "--no-ray-phong"}),
              0)
        << readFile(f.in / "stderr.txt");
    EXPECT_FALSE(fs::exists(leftover)) << readFile(f.in / "stderr.txt");
}

// The bench report's three files over a full disk: the old report stays, all three files of it.
TEST(NothingLost, BenchReportIsKeptWhole) {
    Folders f;
    writeShard(f.in / "shard");
    const fs::path merged = f.out / "merged";
    ASSERT_EQ(runShadediff(f, {"bench", "merge", (f.in / "shard").string(), "--out", merged.string()}), 0);
    std::map<std::string, std::string> before;
    for (const char* file : {"results.csv", "results.json", "report.html"}) before[file] = readFile(merged / file);
    // A second shard with bigger rows: the new report does not fit under the limit.
    writeShard(f.in / "shard2");
    for (const auto& e : fs::directory_iterator(f.in / "shard2" / "jobs")) {
        std::string text = readFile(e.path());
        size_t at = text.find("xxx");
        writeFile(e.path(), text.insert(at, std::string(20000, 'y')));
    }
    Limits limits;
    limits.fileSize = 40 * 1024;
    // Later folders win on equal ids: shard2's bigger rows make the report.
    int status = runShadediff(f, {"bench", "merge", (f.in / "shard").string(), (f.in / "shard2").string(), "--out",
                                  merged.string()},
                              limits);
    EXPECT_EQ(testproc::exitCode(status), 3) << readFile(f.in / "stderr.txt");
    for (const auto& [file, text] : before) EXPECT_EQ(readFile(merged / file), text) << file;
    for (const auto& name : entries(merged)) EXPECT_NE(name.rfind('.', 0), 0u) << "left " << name;
}

// No test hook in the product: the variable that once made `bench` kill itself does nothing, and
// the executable does not contain its name.
TEST(NothingLost, NoKillHookInTheProduct) {
    Folders f;
    std::string exe = readFile(SHADEDIFF_EXE);
    EXPECT_EQ(exe.find("SHADEDIFF_BENCH_KILL_AFTER"), std::string::npos);
    writeFile(f.in / "suite.json", std::string(R"({ "name": "tiny", "image": { "width": 8, "height": 6 },
      "sweeps": [ { "name": "ball", "scene": "scene.json",
        "parameters": [ { "name": "shininess", "path": "/materials/m/shininess", "values": [8, 64] } ] } ] })"));
    int status = runShadediff(f, {"bench", (f.in / "suite.json").string(), "--out", (f.out / "b").string(),
                                  "--ray-twins"},
                              {}, {{"SHADEDIFF_BENCH_KILL_AFTER", "1"}, {"SHADEDIFF_NO_PROGRESS", "1"}});
    EXPECT_EQ(testproc::exitCode(status), 0) << readFile(f.in / "stderr.txt");
    EXPECT_TRUE(fs::is_regular_file(f.out / "b" / "results.csv"));
}
