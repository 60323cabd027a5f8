#pragma once
// Stored bench results (pipeline-internal): reading and writing the job files under DIR/jobs and
// reading DIR/manifest.json. Kept apart from the rendering so that fuzz/fuzz_bench.cpp can feed
// these readers without linking a renderer.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/bench.h"

namespace pipeline::store {

// The version written into each job file; a file of another version is refused (exit 2).
constexpr const char* kJobFormat = "shadediff-bench-job-1";

struct StoredJob {
    std::string id;
    size_t index = 0;
    std::vector<BenchRow> rows;
    std::filesystem::path file;
};

// One job file (exit 2 naming it when it is not one of this version); nothing when it is gone.
std::optional<StoredJob> readJobFile(const std::filesystem::path& file);
// The text of a job file for `job` with `rows`.
std::string jobFileText(const BenchJob& job, const std::vector<BenchRow>& rows);
// Every job file under dir/jobs in index order (hidden temporaries of interrupted writes skipped).
std::vector<StoredJob> readStoredJobs(const std::filesystem::path& dir);
// The job ids listed in dir/manifest.json (none when there is no manifest), and its suite name.
std::vector<std::string> manifestJobs(const std::filesystem::path& dir, std::string* suite);

// The results folder (bench_folder.cpp): files written whole or not at all; the folder created
// (exit 2 when a file stands in its place, 3 when it cannot be made); the manifest of `all`.
void writeTextAtomically(const std::filesystem::path& file, const std::string& text);
void ensureFolder(const std::filesystem::path& dir);
void writeManifest(const std::filesystem::path& out, const std::string& suite, const std::vector<BenchJob>& all,
                   Shard shard);

} // namespace pipeline::store
