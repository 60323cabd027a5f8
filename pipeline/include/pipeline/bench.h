#pragma once
// The `bench` job: shading-accuracy sweeps. A suite (JSON) names base scenes and the scene keys to
// vary; every point of a sweep's cartesian product is one job that renders the ray caster's `exact`
// reference, its `phong` on the same mesh, and raster flat / gouraud / phong, and compares them.
// Each finished job is stored as DIR/jobs/<id>.json (atomically), so runs resume and shards merge.
// Format and recipes: docs/bench.md.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace core {
class SceneFileCache; // core/scene.h
}

namespace pipeline {

// One varied quantity. Each value sets every path (JSON pointers into the base scene); a value is
// either one JSON value for all paths or an array with one JSON value per path.
struct BenchParameter {
    std::string name;                // column name in the results ("segments", "light", ...)
    std::string role;                // "tessellation", "shininess", "group" (plots: x, series, panel) or
                                     // "frequency" (texture sweeps: the x of the error-vs-frequency plot)
    std::vector<std::string> paths;  // JSON pointers, e.g. "/objects/0/segments"
    std::vector<std::string> values; // JSON text of each value, as it is written into the scene
    std::vector<std::string> labels; // one per value: the cell in the results ("64", "spot")
};

// What a sweep's jobs measure (docs/bench.md): "shading" (the ray caster's exact reference against
// flat / gouraud / phong) or "texture" (a 256-spp ray render with min_filter nearest on level 0
// against every min filter, per distance band).
inline constexpr const char* kShadingSweep = "shading";
inline constexpr const char* kTextureSweep = "texture";

struct BenchSweep {
    std::string name;                  // unique in the suite; [a-z0-9_-]
    std::string kind = kShadingSweep;  // kShadingSweep or kTextureSweep
    std::filesystem::path scene;       // base scene file (resolved against the suite's folder)
    std::string sceneJson;             // the base scene, parsed (comments stripped) and re-dumped
    std::vector<BenchParameter> parameters; // the product is taken in this order (last varies fastest)
};

// The most jobs one suite may expand to (the product of each sweep's value counts, summed over
// its sweeps), checked before any job is made (docs/bench.md).
inline constexpr size_t kMaxBenchJobs = 10000;

struct BenchSuite {
    std::string name;                  // "accuracy", "quick", ...
    std::filesystem::path file;        // the suite file ("" for a suite made from scene files)
    int width = 256;                   // image size of every render, pixels
    int height = 192;
    std::vector<BenchSweep> sweeps;
};

// One point of a sweep: the edited scene text and what was set.
struct BenchJob {
    size_t index = 0;                  // position in the suite's job list (0-based)
    std::string id;                    // "<sweep>-<index>-<hash>": the hash covers scene text + size
    std::string sweep;
    std::string kind = kShadingSweep;  // the sweep's kind
    std::vector<std::pair<std::string, std::string>> parameters; // name -> label, in parameter order
    std::vector<std::string> roles;    // role of each parameter (same order)
    std::string sceneText;             // the base scene with the values written in (JSON)
    std::filesystem::path sceneFile;   // the base scene (for messages and relative paths)
    int width = 0;
    int height = 0;
    // The texture and OBJ files of the suite's scenes, read once for every job expandJobs made
    // (null: each load reads its own).
    std::shared_ptr<core::SceneFileCache> files;
};

// Reads a suite file. A file without a "sweeps" key is taken as a base scene with the default
// sweep (tessellation of every sphere, shininess of every material; docs/bench.md). `quick`
// selects each parameter's "quick" values and caps the image at 128 x 96. Strict like the scene
// loader: an unknown key, a path that names nothing or a value the scene loader refuses is an
// exit-2 error naming the file and the key.
BenchSuite loadBenchSuite(const std::filesystem::path& file, bool quick);
// Several files (suites or scenes) as one suite; sweep names must stay unique.
BenchSuite loadBenchSuites(const std::vector<std::filesystem::path>& files, bool quick);
// The default suite, bench/accuracy.json (loadBenchSuites' `quick` reduces it), looked up in
// $SHADEDIFF_BENCH_DIR, ./bench, beside the build tree's source and in an install tree's
// share/shadediff/bench. Exit 2 when not found.
std::filesystem::path defaultSuiteFile();

// The cartesian product of every sweep, in suite order; every job's scene is checked by the
// strict scene loader (exit 2 naming the sweep and the values on the first one it refuses). The
// files those scenes read stay in the jobs' shared cache, so running them reads none again.
std::vector<BenchJob> expandJobs(const BenchSuite& suite);

// "K/N" with 1 <= K <= N: the shard that runs jobs with index % N == K - 1. Exit 2 otherwise.
struct Shard {
    int k = 1;
    int n = 1;
};
Shard parseShard(const std::string& text);
std::vector<BenchJob> shardJobs(const std::vector<BenchJob>& jobs, Shard shard);

// One results cell: null, a number or a string.
using BenchValue = std::variant<std::monostate, double, std::string>;
// One row of results: one job x one raster mode; columns in a stable order.
struct BenchRow {
    std::vector<std::pair<std::string, BenchValue>> cells;
    const BenchValue* find(const std::string& column) const; // nullptr when absent
    std::optional<double> number(const std::string& column) const;
    std::string text(const std::string& column) const;       // "" when absent or null
    void set(const std::string& column, BenchValue value);    // replaces or appends
};

// Columns that are measured times (they differ between runs; everything else is deterministic).
bool isTimingColumn(const std::string& column);

struct BenchOptions {
    std::filesystem::path out;         // results folder (created; exit 3 when not writable)
    int jobs = 1;                      // jobs run at once on this machine (>= 1)
    Shard shard;                       // the slice of the job list to run
    bool progress = true;              // a bar with the time left on stderr when it is a terminal
    bool forceRayTwins = false;        // use the ray caster's flat/gouraud/phong even when GL works
};

struct BenchSummary {
    size_t total = 0;                  // jobs in this shard
    size_t alreadyDone = 0;            // found in DIR/jobs and not run again
    size_t ran = 0;                    // run by this call
    std::string raster;                // "gl" or "ray-twin" for the jobs run by this call
    std::string fallbackReason;        // why no GL context, when raster is "ray-twin"
};

// Runs the jobs of `shard` not yet stored under out/jobs, stores each as it finishes, then writes
// results.csv, results.json and report.html over every job stored in `out` that belongs to the suite.
BenchSummary runBench(const BenchSuite& suite, const BenchOptions& options);

// Runs one job and returns its rows: a shading job's flat, gouraud, phong; a texture job's one row
// per min filter x distance band (and per filter over all bands). rasterAvailable false: ray twins
// (for texture jobs the ray caster with GL's quad derivatives). With `imagesOut` (a results folder)
// the job's renders go to imagesOut/images/<id>/ first (docs/bench.md, "Images").
std::vector<BenchRow> runBenchJob(const BenchJob& job, bool rasterAvailable, int threads,
                                  const std::filesystem::path& imagesOut = {});

// Reads every DIR/jobs/*.json (later folders win on equal ids), writes them under `out`/jobs and
// the report files to `out`. Returns the number of jobs merged. Exit 2 when a folder holds no jobs.
size_t mergeBench(const std::vector<std::filesystem::path>& dirs, const std::filesystem::path& out);

// The rows of every job stored under dir/jobs, in job-index order.
std::vector<BenchRow> readBenchRows(const std::filesystem::path& dir);

// Writes results.csv, results.json and report.html into `dir` from `rows` (atomically).
void writeBenchReport(const std::vector<BenchRow>& rows, const std::filesystem::path& dir,
                      const std::string& title);

// The distance bands of a texture job: the textured interior pixels split into this many bands of
// equal width in log depth, band 1 nearest.
inline constexpr int kTextureBands = 4;
// The supersampling of a texture job's reference (ray --spp 256, min_filter nearest, level 0).
inline constexpr int kTextureReferenceSpp = 256;

// Peak-loss model for the report and the physics test (docs/bench.md). delta is the angle between
// neighbouring vertex normals (radians); m = 1 for blinn-phong (N.H), 2 for phong (R.V turns twice
// as fast as N). predictedPeakLoss = 1 - cos^f(m delta / 2): the highlight centred on an edge.
double predictedPeakLoss(double shininess, double deltaRadians, int angleFactor);
// The interpolation bound: the peak at the centre of a grid cell with steps du, dv (radians), whose
// nearest vertex is sqrt(du^2 + dv^2) / 2 away: 1 - cos^f(m sqrt(du^2 + dv^2) / 2).
double boundPeakLoss(double shininess, double du, double dv, int angleFactor);

} // namespace pipeline
