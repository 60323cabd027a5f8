#pragma once
// The `compare` job: two images (files or renders) -> metrics, masks, highlight analyses, maps,
// a JSON report and the one-screen summary. Thresholds give the exit status of docs/cli.md.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmp/analysis.h"
#include "cmp/maps.h"
#include "cmp/metrics.h"

namespace cmp {

struct CompareOptions {
    std::vector<Metric> metrics = allMetrics();
    MaskMode mask = MaskMode::All;
    std::string layer;               // "" = the total (R, G, B); else an AOV layer name
    Metric heatmapMetric = Metric::Flip; // which per-pixel error the heat map shows (first of metrics when absent)
    AnalysisOptions analysis;        // highlight threshold (fraction of the reference's max)
    bool analyzeLayers = true;       // run the specular / diffuse analysis when both carry the layers
    bool keepMaps = false;           // keep the per-pixel error map and images in the Report
};

enum class Verdict { Pass, Warn, Fail };
const char* toString(Verdict verdict); // "PASS", "WARN", "FAIL"

struct Report {
    std::string reference;           // names as given (files) or labels (renders)
    std::string test;
    int width = 0;
    int height = 0;
    MaskMode mask = MaskMode::All;
    std::string layer;               // "" = total
    Metrics metrics;
    size_t coverageMismatch = 0;     // pixels whose object id differs (0 without ids)
    CoverageSplit coverage;          // that mismatch split into silhouette band and interior (holes)
    std::vector<std::string> notes;  // conversions, mask fallbacks, ... (one sentence each)
    std::optional<LayerAnalysis> specular; // present when both carry `specular`
    std::optional<LayerAnalysis> diffuse;  // present when both carry `diffuse`
    // Filled with keepMaps: the prepared inputs (linear unless noted), the mask and the error map.
    RgbImage refRgb, testRgb;
    bool refSrgb = false, testSrgb = false; // values still sRGB-encoded (both 8-bit: no conversion)
    Mask maskUsed;
    Metric mapMetric = Metric::Flip;
    std::vector<float> errorMap;
};

// Compares two images already in memory (each as core::readImage or core::frameAllLayers gives it).
// Throws core::Error (exit 2) naming both names on a size mismatch or a missing layer.
Report compareImages(const core::Image& ref, const core::Image& test, const std::string& refName,
                     const std::string& testName, const CompareOptions& options);
// The same from files (any format OpenImageIO reads); an unreadable file is an exit-2 error whose
// message names both files.
Report compareFiles(const std::filesystem::path& ref, const std::filesystem::path& test,
                    const CompareOptions& options);

// The verdict of `metric` against thresholds (either may be absent). For psnr and ssim lower is
// worse: fail when value < fail; for the others fail when value > fail. A metric not computed is
// an exit-2 error.
Verdict judge(const Report& report, Metric metric, std::optional<double> fail, std::optional<double> warn);

// The --json document: reference, test, width, height, pixels, mask, metrics (psnr null with
// "identical": true when mse == 0), coverage_mismatch and its split (coverage_silhouette,
// coverage_interior, ...), notes, layer, specular/diffuse analyses, and verdict when given.
std::string toJson(const Report& report, std::optional<Verdict> verdict = std::nullopt,
                   std::optional<Metric> judgedMetric = std::nullopt, int indent = 2);

// The stable one-screen summary, ending in a line "PASS", "WARN" or "FAIL" when a verdict is given.
std::string summary(const Report& report, std::optional<Verdict> verdict = std::nullopt,
                    std::optional<Metric> judgedMetric = std::nullopt);

// Writes maps of a report made with keepMaps (atomically, any OpenImageIO format; 8-bit sRGB).
void writeHeatmap(const Report& report, const std::filesystem::path& file);
void writeSignedMap(const Report& report, const std::filesystem::path& file);
void writeMontage(const Report& report, const std::filesystem::path& file);
// The lost-energy map of an analysis through magma with a bar (atomically).
void writeLostEnergyMap(const LayerAnalysis& analysis, const std::filesystem::path& file);

} // namespace cmp
