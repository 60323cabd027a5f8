// A bench results folder: creating it, its manifest, reading its rows back and merging folders
// (the job files themselves: bench_store.cpp).
#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_store.h"
#include "core/error.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "pipeline/bench.h"

namespace pipeline {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace store {

void writeTextAtomically(const fs::path& file, const std::string& text) { core::writeTextFile(file, text); }

void ensureFolder(const fs::path& dir) {
    std::error_code ec;
    // A file where the folder should be is a usage error (exit 2), as `diff --out` says.
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        core::fail(dir.string() + ": an existing file where the output folder should be");
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) core::failEnvironment(dir.string() + ": cannot create the output folder");
}

void writeManifest(const fs::path& out, const std::string& suite, const std::vector<BenchJob>& all, Shard shard) {
    ordered_json doc;
    doc["format"] = "shadediff-bench-manifest-1";
    doc["suite"] = suite;
    doc["shard"] = std::to_string(shard.k) + "/" + std::to_string(shard.n);
    doc["width"] = all.empty() ? 0 : all[0].width;
    doc["height"] = all.empty() ? 0 : all[0].height;
    doc["jobs"] = ordered_json::array();
    for (const auto& j : all) doc["jobs"].push_back(j.id);
    writeTextAtomically(out / "manifest.json", doc.dump(1) + "\n");
}

} // namespace store

using namespace store;

std::vector<BenchRow> readBenchRows(const fs::path& dir) {
    std::vector<BenchRow> rows;
    for (auto& s : readStoredJobs(dir))
        for (auto& r : s.rows) rows.push_back(std::move(r));
    return rows;
}

size_t mergeBench(const std::vector<fs::path>& dirs, const fs::path& out) {
    if (dirs.empty()) core::fail("bench merge: no result folders given");
    std::map<std::string, StoredJob> byId;
    std::set<std::string> expected;
    std::string suite;
    std::error_code ec;
    for (const auto& d : dirs) {
        if (fs::exists(out, ec) && fs::equivalent(out, d, ec))
            core::fail(out.string() + ": --out is one of the folders merged (" + d.string() +
                       "); merge into a new folder");
        std::vector<StoredJob> jobs = readStoredJobs(d);
        if (jobs.empty()) core::fail(d.string() + ": no bench results (no jobs/*.json)");
        for (auto& j : jobs) byId[j.id] = std::move(j);
        for (auto& id : manifestJobs(d, &suite)) expected.insert(id);
    }
    core::checkOutputFolder(out);
    // A new folder appears complete or not at all (staged beside it, renamed in one step); in an
    // existing one every file is put in place together at the end.
    core::OutputTransaction together(out);
    if (fs::is_directory(out, ec)) ensureFolder(out / "jobs");
    std::vector<StoredJob> merged;
    for (auto& [id, j] : byId) merged.push_back(std::move(j));
    std::sort(merged.begin(), merged.end(), [](const StoredJob& a, const StoredJob& b) {
        return a.index != b.index ? a.index < b.index : a.id < b.id;
    });
    std::vector<BenchRow> rows;
    ordered_json manifest;
    manifest["format"] = "shadediff-bench-manifest-1";
    manifest["suite"] = suite;
    manifest["merged_from"] = ordered_json::array();
    for (const auto& d : dirs) manifest["merged_from"].push_back(d.string());
    manifest["jobs"] = ordered_json::array();
    for (const auto& id : expected) manifest["jobs"].push_back(id);
    for (auto& j : merged) {
        writeTextAtomically(out / "jobs" / j.file.filename(), core::readInputFile(j.file, "bench job file"));
        for (auto& r : j.rows) rows.push_back(std::move(r));
    }
    writeTextAtomically(out / "manifest.json", manifest.dump(1) + "\n");
    size_t missing = 0;
    for (const auto& id : expected)
        if (!byId.count(id)) ++missing;
    if (missing)
        std::fprintf(stderr, "bench merge: %zu of %zu jobs of the suite are in no folder (shards not run yet?)\n",
                     missing, expected.size());
    writeBenchReport(rows, out, suite.empty() ? "bench" : suite);
    together.commit();
    return merged.size();
}

} // namespace pipeline
