// Long bench runs (issue 6, docs/bench.md "Resuming"): a run killed by SIGKILL from outside (once N
// jobs are stored, or at a random moment) and started again with the same command runs
// only the jobs not stored, never shows a truncated job file, and ends with the results of an
// uninterrupted run; --shard K/N + `bench merge` and --jobs 2 give the same results too.
// A small suite (10 jobs at 64 x 48) written into a fresh folder per test.
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline/bench.h"
#include "process_support.h"
#include "test_support.h"

namespace fs = std::filesystem;

namespace {

using testutil::readFile;

constexpr size_t kJobs = 10;

std::string suiteText() {
    const std::string scenes = std::string(SHADEDIFF_SOURCE_DIR) + "/bench/scenes/";
    return R"({ "name": "resume", "image": { "width": 64, "height": 48 },
  "sweeps": [
    { "name": "ball", "scene": ")" +
           scenes + R"(sphere.json",
      "parameters": [
        { "name": "shininess", "path": "/materials/shiny/shininess", "values": [8, 64] },
        { "name": "segments", "paths": ["/objects/0/segments", "/objects/0/rings"],
          "values": [[8, 4], [16, 8], [32, 16], [64, 32]], "labels": ["8", "16", "32", "64"] } ] },
    { "name": "floor", "scene": ")" +
           scenes + R"(plane.json",
      "parameters": [ { "name": "subdivisions", "path": "/objects/0/subdivisions", "values": [[2, 2], [8, 8]] } ] }
  ] })";
}

struct Folder {
    fs::path root;
    Folder() {
        std::string tmpl = (fs::temp_directory_path() / "shadediff-bench-resume-XXXXXX").string();
        if (!mkdtemp(tmpl.data())) std::abort();
        root = tmpl;
        std::ofstream(root / "suite.json") << suiteText();
    }
    ~Folder() {
        std::error_code ec;
        fs::remove_all(root, ec);
    }
    fs::path suite() const { return root / "suite.json"; }
};

// Starts the executable with `args`, stdout and stderr to `log`, `env` added to the environment,
// `limits` set in it.
pid_t start(const std::vector<std::string>& args, const fs::path& log,
            const std::vector<std::pair<std::string, std::string>>& env = {},
            const std::vector<testproc::Limit>& limits = {}) {
    testproc::Options o;
    o.args = {SHADEDIFF_EXE};
    o.args.insert(o.args.end(), args.begin(), args.end());
    o.log = log.string();
    o.redirect = testproc::Redirect::StdoutAndStderr;
    o.env = {{"SHADEDIFF_NO_PROGRESS", "1"}};
    o.env.insert(o.env.end(), env.begin(), env.end());
    o.limits = limits;
    return testproc::start(o);
}

// Runs to the end; returns the exit code (128 + signal when killed).
int run(const std::vector<std::string>& args, const fs::path& log) {
    return testproc::exitCode(testproc::wait(start(args, log)));
}

std::vector<std::string> benchArgs(const Folder& f, const fs::path& out, std::vector<std::string> more = {}) {
    std::vector<std::string> a = {"bench", f.suite().string(), "--out", out.string()};
    a.insert(a.end(), more.begin(), more.end());
    return a;
}

// The visible job files (hidden names are writes in progress) with their inode and mtime.
struct Stamp {
    ino_t inode = 0;
    long long mtimeNs = 0;
    bool operator==(const Stamp& o) const { return inode == o.inode && mtimeNs == o.mtimeNs; }
};
std::map<std::string, Stamp> jobFiles(const fs::path& out) {
    std::map<std::string, Stamp> files;
    std::error_code ec;
    if (!fs::is_directory(out / "jobs", ec)) return files;
    for (const auto& e : fs::directory_iterator(out / "jobs", ec)) {
        std::string name = e.path().filename().string();
        if (name.empty() || name[0] == '.') continue;
        struct stat st {};
        if (::stat(e.path().c_str(), &st) != 0) continue;
        files[name] = {st.st_ino, (long long)st.st_mtim.tv_sec * 1000000000LL + st.st_mtim.tv_nsec};
    }
    return files;
}

// A complete job file: valid JSON, this format, its rows (flat, gouraud, phong) all there.
std::string checkJobFile(const fs::path& file) {
    std::string text = readFile(file);
    try {
        auto doc = nlohmann::json::parse(text);
        if (doc.value("format", "") != "shadediff-bench-job-1") return "wrong format";
        if (!doc.contains("rows") || doc["rows"].size() != 3) return "not 3 rows";
        if (file.stem().string() != doc.value("id", "")) return "id differs from the file name";
        return "";
    } catch (const std::exception& e) {
        return std::string("not complete JSON (") + std::to_string(text.size()) + " bytes): " + e.what();
    }
}

// Reads every visible job file, over and over, while a run goes on; records any incomplete one.
struct Watcher {
    fs::path out;
    std::atomic<bool> stop{false};
    std::atomic<size_t> reads{0};
    std::vector<std::string> problems;
    std::thread thread;
    explicit Watcher(fs::path o) : out(std::move(o)) {
        thread = std::thread([this] {
            while (!stop) {
                for (const auto& [name, stamp] : jobFiles(out)) {
                    fs::path file = out / "jobs" / name;
                    std::error_code ec;
                    if (!fs::exists(file, ec)) continue;
                    std::string why = checkJobFile(file);
                    // A job's images are complete before its job file appears (images.json last).
                    if (why.empty() && !fs::exists(out / "images" / file.stem() / "images.json", ec))
                        why = "stored before its images/" + file.stem().string() + "/images.json";
                    ++reads;
                    if (!why.empty() && problems.size() < 10) problems.push_back(name + ": " + why);
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(2));
            }
        });
    }
    std::vector<std::string> finish() {
        stop = true;
        thread.join();
        return problems;
    }
};

// The rows of a results folder without the measured times, as text, one row per line.
std::vector<std::string> results(const fs::path& out) {
    std::vector<std::string> lines;
    for (const pipeline::BenchRow& r : pipeline::readBenchRows(out)) {
        std::string line;
        for (const auto& [k, v] : r.cells)
            if (!pipeline::isTimingColumn(k)) line += k + "=" + r.text(k) + ";";
        lines.push_back(line);
    }
    return lines;
}

// Every file under images/ (the renders behind the report's thumbnails), by its path in there.
std::map<std::string, std::string> imageFiles(const fs::path& out) {
    std::map<std::string, std::string> files;
    std::error_code ec;
    if (!fs::is_directory(out / "images", ec)) return files;
    for (const auto& e : fs::recursive_directory_iterator(out / "images"))
        if (e.is_regular_file()) files[fs::relative(e.path(), out / "images").string()] = readFile(e.path());
    return files;
}

// The files of images/ in which two folders differ (missing on one side, or other bytes).
std::string imagesDiffer(const fs::path& a, const fs::path& b) {
    const auto x = imageFiles(a), y = imageFiles(b);
    std::string out;
    for (const auto& [name, bytes] : x)
        if (!y.count(name) || y.at(name) != bytes) out += " " + name + (y.count(name) ? " (other bytes)" : " (extra)");
    for (const auto& [name, bytes] : y)
        if (!x.count(name)) out += " " + name + " (missing)";
    return out;
}

// results.json as written, without the timing columns.
nlohmann::json resultsJson(const fs::path& out) {
    auto doc = nlohmann::json::parse(readFile(out / "results.json"));
    for (auto& row : doc["rows"])
        for (const char* c : {"ray_mrays_s", "ray_phong_mrays_s", "ray_ms", "raster_ms", "job_s"}) row.erase(c);
    return doc;
}

class BenchResume : public testing::Test {
  protected:
    void SetUp() override {
        baseline_ = f_.root / "baseline";
        auto t0 = std::chrono::steady_clock::now();
        ASSERT_EQ(run(benchArgs(f_, baseline_), f_.root / "baseline.log"), 0) << readFile(f_.root / "baseline.log");
        jobSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kJobs;
        ASSERT_EQ(jobFiles(baseline_).size(), kJobs);
        const auto images = imageFiles(baseline_);
        for (const auto& [name, stamp] : jobFiles(baseline_))
            ASSERT_TRUE(images.count(fs::path(name).stem().string() + "/images.json")) << name << " has no images";
        expected_ = results(baseline_);
        ASSERT_EQ(expected_.size(), 3 * kJobs);
    }
    // The results, results.json (timings aside) and every file of images/ of an uninterrupted run.
    void expectLikeTheBaseline(const fs::path& out) const {
        EXPECT_EQ(results(out), expected_);
        EXPECT_EQ(resultsJson(out), resultsJson(baseline_));
        EXPECT_EQ(imagesDiffer(out, baseline_), "") << "images/ differs from an uninterrupted run's";
    }
    static void expectNoIncompleteFile(Watcher& watch) {
        auto problems = watch.finish();
        EXPECT_TRUE(problems.empty()) << problems.front();
    }
    Folder f_;
    fs::path baseline_;
    double jobSeconds_ = 0; // the baseline's wall time per job (start-up included: an overestimate)
    std::vector<std::string> expected_;
};

// Stops the run with SIGKILL from outside the moment `files` job files are visible (watched every
// millisecond), as a killed cluster job would. Returns the job files stored when it died. The
// product has no hook for this: it is killed the way a user or a scheduler kills it.
std::map<std::string, Stamp> killWhenStored(pid_t pid, size_t files, const fs::path& out, const fs::path& log) {
    auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
    while (jobFiles(out).size() < files && std::chrono::steady_clock::now() < deadline) {
        if (auto ended = testproc::poll(pid)) {
            ADD_FAILURE() << "the run ended before the kill: " << readFile(log);
            return jobFiles(out);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ::kill(pid, SIGKILL);
    int s = testproc::wait(pid);
    EXPECT_TRUE(WIFSIGNALED(s) && WTERMSIG(s) == SIGKILL) << readFile(log);
    return jobFiles(out);
}

TEST_F(BenchResume, KilledAfterThreeJobsResumesWithoutRepeatingThem) {
    fs::path out = f_.root / "run";
    Watcher watch(out);
    // One job at a time: killed right after the third is stored (a fourth may finish in the
    // millisecond before the kill lands; the counts below are taken from what is there).
    auto before = killWhenStored(start(benchArgs(f_, out), f_.root / "killed.log"), 3, out, f_.root / "killed.log");
    ASSERT_GE(before.size(), 3u);
    ASSERT_LT(before.size(), kJobs);
    EXPECT_FALSE(fs::exists(out / "results.csv")) << "a killed run has no report yet";
    const size_t stored = before.size();

    ASSERT_EQ(run(benchArgs(f_, out), f_.root / "resume.log"), 0) << readFile(f_.root / "resume.log");
    std::string log = readFile(f_.root / "resume.log");
    const std::string n = std::to_string(stored), left = std::to_string(kJobs - stored);
    EXPECT_NE(log.find(left + " run now, " + n + " already stored"), std::string::npos) << log;
    EXPECT_NE(log.find("resuming: " + n + " of 10 jobs already stored"), std::string::npos) << log;
    auto after = jobFiles(out);
    EXPECT_EQ(after.size(), kJobs);
    for (const auto& [name, stamp] : before) {
        ASSERT_TRUE(after.count(name)) << name;
        EXPECT_TRUE(after[name] == stamp) << name << " was written again";
    }
    expectNoIncompleteFile(watch);
    EXPECT_GT(watch.reads.load(), 0u);
    expectLikeTheBaseline(out);

    // A third run finds everything stored and renders nothing.
    ASSERT_EQ(run(benchArgs(f_, out), f_.root / "again.log"), 0);
    EXPECT_NE(readFile(f_.root / "again.log").find("0 run now, 10 already stored"), std::string::npos);
    EXPECT_TRUE(jobFiles(out) == after);

    // A stored job whose images lost a PNG, and one whose data.js is empty, run again (one line
    // says so) and their images come back byte for byte; the other eight are kept as they were.
    auto it = after.begin();
    const std::string lostPng = fs::path(it->first).stem().string(), emptied = fs::path((++it)->first).stem().string();
    ASSERT_TRUE(fs::remove(out / "images" / lostPng / "raster-flat.png"));
    std::ofstream(out / "images" / emptied / "data.js", std::ios::trunc).flush();
    ASSERT_EQ(run(benchArgs(f_, out), f_.root / "images.log"), 0) << readFile(f_.root / "images.log");
    log = readFile(f_.root / "images.log");
    const std::string line = "bench: running again 2 stored jobs whose images are incomplete (";
    const size_t at = log.find(line);
    ASSERT_NE(at, std::string::npos) << log;
    const std::string named = log.substr(at + line.size(), log.find('\n', at) - at - line.size());
    EXPECT_TRUE(named == (out / "images" / lostPng / "raster-flat.png").string() + " is missing, ...)" ||
                named == (out / "images" / emptied / "data.js").string() + " is unreadable, ...)")
        << named;
    EXPECT_NE(log.find("2 run now, 8 already stored"), std::string::npos) << log;
    const auto rewritten = jobFiles(out);
    for (const auto& [name, stamp] : after)
        if (name != lostPng + ".json" && name != emptied + ".json") {
            EXPECT_TRUE(rewritten.at(name) == stamp) << name;
        }
    expectLikeTheBaseline(out);

    // A re-run that fails (here a file-size limit of 8 KiB that data.js passes: exit 3) loses
    // nothing stored: the job file is put back as it was, so jobs/ still agrees with results.csv.
    const fs::path jobFile = out / "jobs" / (lostPng + ".json");
    const std::string storedText = readFile(jobFile);
    ASSERT_TRUE(fs::remove(out / "images" / lostPng / "data.js"));
    const fs::path fszLog = f_.root / "fsz.log";
    EXPECT_EQ(testproc::exitCode(testproc::wait(start(benchArgs(f_, out), fszLog, {}, {{RLIMIT_FSIZE, 8 * 1024}}))), 3)
        << readFile(fszLog);
    EXPECT_NE(readFile(fszLog).find("File too large"), std::string::npos) << readFile(fszLog);
    EXPECT_TRUE(readFile(jobFile) == storedText) << "the failed re-run lost or changed the stored job";
    EXPECT_FALSE(fs::exists(out / "jobs" / ("." + lostPng + ".json.rerun")));
    EXPECT_EQ(jobFiles(out).size(), kJobs);

    // Something else than a folder at images/<id> (a file here) is not bench's: one line names it,
    // exit 2, and it is left as it was, as is the job file.
    fs::remove_all(out / "images" / lostPng);
    std::ofstream(out / "images" / lostPng) << "mine\n";
    ASSERT_EQ(run(benchArgs(f_, out), f_.root / "file.log"), 2) << readFile(f_.root / "file.log");
    EXPECT_EQ(readFile(f_.root / "file.log"), "shadediff: error: " + (out / "images" / lostPng).string() +
                                                  ": is a file where bench keeps a job's images; bench did not "
                                                  "write it and leaves it: move it away\n");
    EXPECT_EQ(readFile(out / "images" / lostPng), "mine\n");
    EXPECT_TRUE(readFile(jobFile) == storedText) << "the refusal changed the stored job";

    // Moved away, the job runs again; a job file left aside by a killed re-run (moved aside here
    // by hand) is put back, not run again.
    fs::remove(out / "images" / lostPng);
    const std::string keptName = fs::path(std::next(after.begin(), 2)->first).stem().string() + ".json";
    fs::rename(out / "jobs" / keptName, out / "jobs" / ("." + keptName + ".rerun"));
    ASSERT_EQ(run(benchArgs(f_, out), f_.root / "moved.log"), 0) << readFile(f_.root / "moved.log");
    EXPECT_NE(readFile(f_.root / "moved.log").find("1 run now, 9 already stored"), std::string::npos)
        << readFile(f_.root / "moved.log");
    EXPECT_TRUE(jobFiles(out).at(keptName).inode == after.at(keptName).inode) << keptName << " was not put back";
    expectLikeTheBaseline(out);
}

TEST_F(BenchResume, KilledFromOutsideAtARandomMomentResumes) {
    std::random_device rd;
    std::mt19937 rng(rd());
    for (int round = 0; round < (testutil::kSanitized ? 1 : 2); ++round) {
        fs::path out = f_.root / ("outside" + std::to_string(round));
        // Kill once some job files are stored (1 to 5 of them), then after a random part of half a
        // job's time, so that the kill lands anywhere in a render or a write, with 2 jobs at once,
        // and at most one more job per worker is stored before it: never all 10.
        size_t waitFor = std::uniform_int_distribution<size_t>(1, 5)(rng);
        int delayUs = std::uniform_int_distribution<int>(0, int(jobSeconds_ * 0.5e6))(rng);
        SCOPED_TRACE("kill after " + std::to_string(waitFor) + " files + " + std::to_string(delayUs) + " us");
        Watcher watch(out);
        pid_t pid = start(benchArgs(f_, out, {"--jobs", "2"}), f_.root / "outside.log");
        auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
        int status = 0;
        bool exited = false;
        while (jobFiles(out).size() < waitFor && std::chrono::steady_clock::now() < deadline) {
            if (auto ended = testproc::poll(pid)) {
                status = *ended;
                exited = true;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        ASSERT_FALSE(exited) << "the run ended before the kill: " << readFile(f_.root / "outside.log");
        std::this_thread::sleep_for(std::chrono::microseconds(delayUs));
        ::kill(pid, SIGKILL);
        status = testproc::wait(pid);
        auto before = jobFiles(out);
        if (WIFSIGNALED(status)) {
            EXPECT_LT(before.size(), kJobs);
        } else {
            ADD_FAILURE() << "the run ended before the kill";
        }
        for (const auto& [name, stamp] : before) EXPECT_EQ(checkJobFile(out / "jobs" / name), "") << name;

        ASSERT_EQ(run(benchArgs(f_, out), f_.root / "resume.log"), 0) << readFile(f_.root / "resume.log");
        std::string log = readFile(f_.root / "resume.log");
        std::string ranNow = std::to_string(kJobs - before.size()) + " run now, " + std::to_string(before.size()) +
                             " already stored";
        EXPECT_NE(log.find(ranNow), std::string::npos) << log;
        auto after = jobFiles(out);
        for (const auto& [name, stamp] : before) EXPECT_TRUE(after[name] == stamp) << name << " was written again";
        expectNoIncompleteFile(watch);
        expectLikeTheBaseline(out);
    }
}

TEST_F(BenchResume, ShardsMergedEqualTheWholeRun) {
    std::vector<std::string> dirs;
    std::set<std::string> seen;
    for (int k = 1; k <= 3; ++k) {
        fs::path out = f_.root / ("shard" + std::to_string(k));
        std::string shard = std::to_string(k) + "/3";
        ASSERT_EQ(run(benchArgs(f_, out, {"--shard", shard}), f_.root / "shard.log"), 0)
            << readFile(f_.root / "shard.log");
        auto files = jobFiles(out);
        EXPECT_EQ(files.size(), k == 1 ? 4u : 3u) << shard; // job indices k-1, k+2, ... of 0..9
        for (const auto& [name, stamp] : files) EXPECT_TRUE(seen.insert(name).second) << name << " in two shards";
        dirs.push_back(out.string());
    }
    EXPECT_EQ(seen.size(), kJobs);
    fs::path merged = f_.root / "merged";
    std::vector<std::string> args = {"bench", "merge"};
    args.insert(args.end(), dirs.begin(), dirs.end());
    args.insert(args.end(), {"--out", merged.string()});
    ASSERT_EQ(run(args, f_.root / "merge.log"), 0) << readFile(f_.root / "merge.log");
    EXPECT_NE(readFile(f_.root / "merge.log").find("10 jobs from 3 folders"), std::string::npos);
    expectLikeTheBaseline(merged);
    EXPECT_TRUE(fs::is_regular_file(merged / "report.html"));

    // Two shards only: the merge says what is missing and reports what it has.
    fs::path partial = f_.root / "partial";
    ASSERT_EQ(run({"bench", "merge", dirs[0], dirs[1], "--out", partial.string()}, f_.root / "partial.log"), 0);
    EXPECT_NE(readFile(f_.root / "partial.log").find("3 of 10 jobs of the suite are in no folder"),
              std::string::npos)
        << readFile(f_.root / "partial.log");
    EXPECT_EQ(results(partial).size(), 3 * 7u);

    // A symbolic link among a shard's images, or where the output keeps them, is refused (exit 2,
    // one line) rather than followed: the merge would copy or overwrite whatever it points at.
    const fs::path secret = f_.root / "secret.txt";
    std::ofstream(secret) << "not an image\n";
    const fs::path shard1 = dirs[0];
    fs::path image;
    for (const auto& e : fs::recursive_directory_iterator(shard1 / "images"))
        if (e.path().extension() == ".png") image = e.path();
    ASSERT_FALSE(image.empty());
    fs::remove(image);
    fs::create_symlink(secret, image);
    const fs::path linked = f_.root / "linked";
    EXPECT_EQ(run({"bench", "merge", dirs[0], dirs[1], dirs[2], "--out", linked.string()}, f_.root / "link.log"), 2);
    std::string err = readFile(f_.root / "link.log");
    EXPECT_NE(err.find(image.string() + ": a symbolic link where bench keeps its own images"), std::string::npos) << err;
    EXPECT_EQ(testutil::lineCount(err), 1u) << err;
    EXPECT_FALSE(fs::exists(linked)) << "a refused merge left its folder";
    fs::remove(image);
    fs::copy_file(merged / "images" / fs::relative(image, shard1 / "images"), image);
    // The output's images/ a link to another folder: nothing is written there.
    const fs::path elsewhere = f_.root / "elsewhere";
    fs::create_directories(elsewhere);
    fs::remove_all(partial / "images");
    fs::create_directory_symlink(elsewhere, partial / "images");
    EXPECT_EQ(run({"bench", "merge", dirs[0], dirs[1], dirs[2], "--out", partial.string()}, f_.root / "link2.log"), 2)
        << readFile(f_.root / "link2.log");
    EXPECT_TRUE(fs::is_empty(elsewhere)) << "the merge wrote through the link";
    // A job whose images are gone is merged with its rows, and the merge says it has no thumbnail.
    fs::remove_all(fs::directory_iterator(fs::path(dirs[2]) / "images")->path());
    const fs::path noImages = f_.root / "no-images";
    ASSERT_EQ(run({"bench", "merge", dirs[0], dirs[1], dirs[2], "--out", noImages.string()}, f_.root / "noim.log"), 0)
        << readFile(f_.root / "noim.log");
    EXPECT_NE(readFile(f_.root / "noim.log").find("1 of 10 jobs have no images/<id>/images.json"), std::string::npos)
        << readFile(f_.root / "noim.log");
    EXPECT_EQ(results(noImages), expected_);
}

TEST_F(BenchResume, TwoJobsAtOnceGiveTheSameResults) {
    fs::path out = f_.root / "parallel";
    Watcher watch(out);
    ASSERT_EQ(run(benchArgs(f_, out, {"--jobs", "2"}), f_.root / "parallel.log"), 0)
        << readFile(f_.root / "parallel.log");
    expectNoIncompleteFile(watch);
    expectLikeTheBaseline(out);
}

TEST(BenchUsage, BadShardAndJobsAreUsageErrors) {
    Folder f_;
    for (std::string shard : {"0/3", "4/3", "1/0", "x", "1/3/5", "-1/3"}) {
        EXPECT_EQ(run(benchArgs(f_, f_.root / "bad", {"--shard", shard}), f_.root / "bad.log"), 2) << shard;
        std::string log = readFile(f_.root / "bad.log");
        EXPECT_EQ(log.rfind("shadediff: error: ", 0), 0u) << log;
        EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
    }
    EXPECT_EQ(run(benchArgs(f_, f_.root / "bad", {"--jobs", "0"}), f_.root / "bad.log"), 2);
    EXPECT_EQ(run({"bench", "merge", (f_.root / "nothing").string(), "--out", (f_.root / "m").string()},
                  f_.root / "bad.log"),
              2)
        << readFile(f_.root / "bad.log");
}

} // namespace
