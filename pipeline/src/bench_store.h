#pragma once
// Stored bench results (pipeline-internal): reading and writing the job files under DIR/jobs and
// reading DIR/manifest.json. Kept apart from the rendering so that fuzz/fuzz_bench.cpp can feed
// these readers without linking a renderer.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "pipeline/bench.h"

namespace core {
struct Frame;
}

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

// A job's images (bench_folder.cpp; docs/bench.md, "Images"): DIR/images/<id>/ holds NAME.png of
// each render (sRGB, the suite's image size), data.js (the report inspector's planes of every render,
// one SD.put each, id "<id>/NAME": report_text.h) and images.json, written last, which lists them.
// A job writes its images before its job file, so a stored job's images are complete; a job run again
// after an interruption empties its folder first and writes the same files again.
struct JobImage {
    std::string name;                   // "reference", "raster-gouraud", ... or a texture filter
    const core::Frame* frame = nullptr;
};
struct StoredImages {
    int width = 0, height = 0;
    std::vector<std::string> objects;   // object names, id - 1
    struct Render {
        std::string name;
        std::optional<glm::vec3> background; // set where the page sums the colour from the layers
    };
    std::vector<Render> renders;        // in the job's order
};
inline constexpr const char* kImagesFolder = "images";
inline constexpr const char* kImagesFormat = "shadediff-bench-images-1";
void writeJobImages(const std::filesystem::path& out, const std::string& id, const std::vector<JobImage>& images,
                    const std::vector<std::string>& objectNames);
// The images stored for job `id` under `out` (nothing when there are none: a job stored by an
// older shadediff); exit 2 naming images.json when it is not one shadediff wrote.
std::optional<StoredImages> readJobImages(const std::filesystem::path& out, const std::string& id);
// What is wrong with the images stored for job `id` under `out` ("" when images.json lists them and
// each is a readable, non-empty file): images.json missing or not shadediff's, a file missing or
// unreadable; the line names the file. A link among them is exit 2 (refuseLinks).
std::string incompleteJobImages(const std::filesystem::path& out, const std::string& id);
// Copies job `id`'s images from folder `from` to `out` and returns their list (nothing when it has none).
std::optional<StoredImages> copyJobImages(const std::filesystem::path& from, const std::filesystem::path& out,
                                          const std::string& id);
// writeBenchReport (pipeline/bench.h) with the jobs' images given (by id), not read from `dir`:
// for a merge, whose images are staged until the report is written.
void writeBenchReport(const std::vector<BenchRow>& rows, const std::filesystem::path& dir, const std::string& title,
                      const std::map<std::string, StoredImages>& images);

} // namespace pipeline::store
