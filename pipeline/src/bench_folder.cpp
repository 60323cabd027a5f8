// A bench results folder: creating it, its manifest, each job's images, reading its rows back and
// merging folders (the job files themselves: bench_store.cpp).
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench_store.h"
#include "core/error.h"
#include "core/image.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "pipeline/bench.h"
#include "report_text.h"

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

// bench reads and writes its images only in real folders and files of its own: a symbolic link
// there (images/, images/<id>/ or a file in it) would read or write whatever it points at (a merge
// copied /etc/passwd that way), so it is refused, exit 2. So is anything but a folder at
// images/<id> (a file, a FIFO): not one bench wrote, so bench neither reads it nor deletes it.
void refuseLinks(const fs::path& root, const std::string& id, const std::vector<std::string>& files = {}) {
    std::vector<fs::path> paths = {root / kImagesFolder, root / kImagesFolder / id};
    for (const std::string& f : files) paths.push_back(root / kImagesFolder / id / f);
    for (const fs::path& p : paths) {
        std::error_code ec;
        const fs::file_status st = fs::symlink_status(p, ec);
        if (fs::is_symlink(st))
            core::fail(p.string() + ": a symbolic link where bench keeps its own images (it follows none)");
        if (p == paths[1] && fs::exists(st) && !fs::is_directory(st)) {
            const char* what = fs::is_regular_file(st) ? "a file" : fs::is_fifo(st) ? "a FIFO" : "not a folder";
            core::fail(p.string() + ": is " + what +
                       " where bench keeps a job's images; bench did not write it and leaves it: move it away");
        }
    }
}

void writeJobImages(const fs::path& out, const std::string& id, const std::vector<JobImage>& images,
                    const std::vector<std::string>& objectNames) {
    if (images.empty()) return;
    refuseLinks(out, id);
    const fs::path dir = out / kImagesFolder / id;
    // A job runs only when it is not stored, so what its folder holds is an earlier run's cut short
    // (SIGKILL leaves that run's temporaries): the job's images start from an empty folder.
    std::error_code ec;
    fs::remove_all(dir, ec);
    ensureFolder(dir);
    ordered_json doc;
    doc["format"] = kImagesFormat;
    doc["width"] = images[0].frame->width;
    doc["height"] = images[0].frame->height;
    doc["objects"] = objectNames;
    doc["renders"] = ordered_json::array();
    std::string data;
    for (const JobImage& im : images) {
        const core::Frame& f = *im.frame;
        core::writeFrame(f, dir / (im.name + ".png"));
        glm::vec3 background(0);
        const bool derived = report::colourFromLayers(f, background);
        data += report::planesScript(id + "/" + im.name, f.width, f.height, report::framePlanes(f, derived));
        ordered_json r = {{"name", im.name}};
        if (derived) r["background"] = {background.x, background.y, background.z};
        doc["renders"].push_back(r);
    }
    writeTextAtomically(dir / "data.js", data);
    writeTextAtomically(dir / "images.json", doc.dump(1) + "\n"); // last: it lists the others
}

std::optional<StoredImages> readJobImages(const fs::path& out, const std::string& id) {
    // Ids are "<sweep>-<hash>" ([a-z0-9_-]); one from a hand-edited job file that could name a
    // path outside the folder has no images.
    if (id.empty() || id.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
        return std::nullopt;
    refuseLinks(out, id, {"images.json"});
    const fs::path file = out / kImagesFolder / id / "images.json";
    std::error_code ec;
    const fs::file_status status = fs::symlink_status(file, ec);
    // Absent is "no images"; a folder on the way that cannot be searched is an error, not absence.
    if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
        core::fail(file.string() + ": cannot read the bench images list: " + ec.message());
    if (!fs::exists(status)) return std::nullopt;
    const std::string text = core::readInputFile(file, "bench images list");
    StoredImages s;
    try {
        const ordered_json doc = ordered_json::parse(text);
        if (doc.value("format", "") != kImagesFormat) throw std::runtime_error("format");
        s.width = doc.at("width").get<int>();
        s.height = doc.at("height").get<int>();
        s.objects = doc.at("objects").get<std::vector<std::string>>();
        for (const ordered_json& r : doc.at("renders")) {
            StoredImages::Render one{r.at("name").get<std::string>(), std::nullopt};
            // A name is a file name in this folder: nothing that could reach outside it.
            if (one.name.empty() || one.name.find_first_of("/\\") != std::string::npos || one.name[0] == '.')
                throw std::runtime_error("name");
            if (r.contains("background")) {
                const auto b = r.at("background").get<std::vector<float>>();
                if (b.size() != 3) throw std::runtime_error("background");
                one.background = glm::vec3(b[0], b[1], b[2]);
            }
            s.renders.push_back(std::move(one));
        }
        if (s.width <= 0 || s.height <= 0) throw std::runtime_error("size");
    } catch (const std::exception&) {
        core::fail(file.string() + ": not a bench images list of this version (format " + std::string(kImagesFormat) +
                   ", as shadediff writes it)");
    }
    return s;
}

std::string incompleteJobImages(const fs::path& out, const std::string& id) {
    const fs::path dir = out / kImagesFolder / id;
    std::optional<StoredImages> s;
    refuseLinks(out, id, {"images.json"}); // a link stays exit 2, as everywhere bench keeps images
    try {
        s = readJobImages(out, id);
    } catch (const core::Error& e) {
        return e.what(); // the file and the real reason: damaged, not readable (permissions), ...
    }
    if (!s) return (dir / "images.json").string() + " is missing";
    std::vector<std::string> files = {"data.js"};
    for (const auto& r : s->renders) files.push_back(r.name + ".png");
    refuseLinks(out, id, files);
    for (const std::string& f : files) {
        const fs::path file = dir / f;
        struct stat st {};
        if (::stat(file.c_str(), &st) != 0) return file.string() + " is missing";
        if (!S_ISREG(st.st_mode) || st.st_size == 0 || ::access(file.c_str(), R_OK) != 0)
            return file.string() + " is unreadable";
    }
    return {};
}

std::optional<StoredImages> copyJobImages(const fs::path& from, const fs::path& out, const std::string& id) {
    std::optional<StoredImages> s = readJobImages(from, id);
    if (!s) return s;
    const fs::path src = from / kImagesFolder / id, dst = out / kImagesFolder / id;
    refuseLinks(out, id);
    std::error_code ec;
    if (fs::is_directory(out, ec)) ensureFolder(dst); // a new folder is staged whole (mergeBench)
    std::vector<std::string> files;
    for (const auto& r : s->renders) files.push_back(r.name + ".png");
    files.push_back("data.js");
    files.push_back("images.json"); // last, as when the job wrote them
    refuseLinks(from, id, files);
    for (const std::string& f : files) {
        std::error_code missing;
        if (!fs::exists(fs::symlink_status(src / f, missing)))
            core::fail((src / f).string() + ": bench image not found, though " + (src / "images.json").string() +
                       " lists it; run the same `shadediff bench` into " + from.string() +
                       " again (it re-renders a job whose images are incomplete), then merge");
        writeTextAtomically(dst / f, core::readInputFile(src / f, "bench image"));
    }
    return s;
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
    std::map<std::string, StoredImages> images;
    ordered_json manifest;
    manifest["format"] = "shadediff-bench-manifest-1";
    manifest["suite"] = suite;
    manifest["merged_from"] = ordered_json::array();
    for (const auto& d : dirs) manifest["merged_from"].push_back(d.string());
    manifest["jobs"] = ordered_json::array();
    for (const auto& id : expected) manifest["jobs"].push_back(id);
    for (auto& j : merged) {
        // The images of the folder the job file came from (dir/jobs/ID.json: dir is two levels up).
        if (auto im = copyJobImages(j.file.parent_path().parent_path(), out, j.id)) images[j.id] = std::move(*im);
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
    // A job stored without images (a folder from before bench kept them, or whose images were
    // removed) is merged with its rows; the report shows no thumbnail for it, and this says so.
    if (images.size() < merged.size())
        std::fprintf(stderr, "bench merge: %zu of %zu jobs have no images/<id>/images.json in their folder: "
                     "the report has no thumbnails for them\n", merged.size() - images.size(), merged.size());
    writeBenchReport(rows, out, suite.empty() ? "bench" : suite, images);
    together.commit();
    return merged.size();
}

} // namespace pipeline
