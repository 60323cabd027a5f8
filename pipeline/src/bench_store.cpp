// Stored bench results: job files and manifests (bench_store.h).
#include "bench_store.h"

#include <algorithm>
#include <exception>

#include "core/error.h"
#include "core/input_file.h"

namespace pipeline::store {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

ordered_json toJson(const BenchValue& v) {
    if (std::holds_alternative<double>(v)) return std::get<double>(v);
    if (std::holds_alternative<std::string>(v)) return std::get<std::string>(v);
    return nullptr;
}

BenchValue fromJson(const ordered_json& v) {
    if (v.is_number()) return v.get<double>();
    if (v.is_string()) return v.get<std::string>();
    if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
    return std::monostate{};
}

} // namespace

std::optional<StoredJob> readJobFile(const fs::path& file) {
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(file, ec))) return std::nullopt; // removed since the listing
    const std::string text = core::readInputFile(file, "bench job file");
    ordered_json doc;
    try {
        doc = ordered_json::parse(text);
    } catch (const std::exception&) {
        core::fail(file.string() + ": not a bench job file (invalid JSON)");
    }
    // The format is compared as JSON: a number there ({"format": 6}) is another file, not an exception.
    if (!doc.is_object() || !doc.contains("format") || doc["format"] != kJobFormat || !doc.contains("id") ||
        !doc.contains("rows") ||
        !doc["rows"].is_array())
        core::fail(file.string() + ": not a bench job file of this version (format " + std::string(kJobFormat) + ")");
    // A hand-edited file can hold any JSON in these places: each is checked, and the message names
    // the file and the key instead of passing on the JSON library's exception.
    auto bad = [&](const std::string& where, const std::string& what) {
        core::fail(file.string() + ": " + where + ": " + what + " (a bench job file as shadediff writes it)");
    };
    StoredJob job;
    job.file = file;
    if (!doc["id"].is_string()) bad("/id", "expected a string");
    job.id = doc["id"].get<std::string>();
    if (doc.contains("index")) {
        if (!doc["index"].is_number_unsigned()) bad("/index", "expected an integer >= 0");
        job.index = doc["index"].get<size_t>();
    }
    for (size_t i = 0; i < doc["rows"].size(); ++i) {
        const ordered_json& r = doc["rows"][i];
        if (!r.is_object()) bad("/rows/" + std::to_string(i), "expected an object");
        BenchRow row;
        for (auto it = r.begin(); it != r.end(); ++it) row.cells.emplace_back(it.key(), fromJson(it.value()));
        job.rows.push_back(std::move(row));
    }
    return job;
}

std::string jobFileText(const BenchJob& job, const std::vector<BenchRow>& rows) {
    ordered_json doc;
    doc["format"] = kJobFormat;
    doc["id"] = job.id;
    doc["index"] = job.index;
    doc["sweep"] = job.sweep;
    ordered_json params = ordered_json::object();
    for (const auto& [n, l] : job.parameters) params[n] = l;
    doc["parameters"] = params;
    doc["rows"] = ordered_json::array();
    for (const auto& row : rows) {
        ordered_json r = ordered_json::object();
        for (const auto& [k, v] : row.cells) r[k] = toJson(v);
        doc["rows"].push_back(r);
    }
    return doc.dump(1) + "\n";
}

// Every job file under dir/jobs (hidden temporary files of an interrupted write are skipped).
std::vector<StoredJob> readStoredJobs(const fs::path& dir) {
    std::vector<StoredJob> jobs;
    std::error_code ec;
    fs::path jobsDir = dir / "jobs";
    if (!fs::is_directory(jobsDir, ec)) return jobs;
    for (const auto& e : fs::directory_iterator(jobsDir, ec)) {
        std::string name = e.path().filename().string();
        if (name.empty() || name[0] == '.' || e.path().extension() != ".json") continue;
        // A visible job file that is not a regular file (a FIFO, a link to a device) is refused by
        // the reader, naming it, instead of being skipped and counted as a job never run.
        if (auto j = readJobFile(e.path())) jobs.push_back(std::move(*j));
    }
    std::sort(jobs.begin(), jobs.end(), [](const StoredJob& a, const StoredJob& b) {
        return a.index != b.index ? a.index < b.index : a.id < b.id;
    });
    return jobs;
}

std::vector<std::string> manifestJobs(const fs::path& dir, std::string* suite) {
    std::vector<std::string> ids;
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(dir / "manifest.json", ec))) return ids;
    const std::string text = core::readInputFile(dir / "manifest.json", "bench manifest");
    try {
        auto doc = ordered_json::parse(text);
        if (suite && doc.contains("suite")) *suite = doc["suite"].get<std::string>();
        for (const auto& j : doc["jobs"]) ids.push_back(j.get<std::string>());
    } catch (const std::exception&) {
        core::fail((dir / "manifest.json").string() + ": not a bench manifest (invalid JSON)");
    }
    return ids;
}

} // namespace pipeline::store
