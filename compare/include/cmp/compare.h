#pragma once
// The `compare` job: two images (files or renders) -> metrics, masks, highlight analyses, maps,
// a JSON report and the one-screen summary. Thresholds give the exit status of docs/cli.md.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmp/analysis.h"
#include "cmp/hdr_flip.h"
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
    double exposure = 0;             // stops: both linear images scaled by 2^exposure before the metrics
    // hdr_flip: Auto computes it when either image holds a value above 1 (linear inputs only).
    enum class Hdr { Auto, On, Off } hdr = Hdr::Auto;
    Tonemapper tonemapper = Tonemapper::Aces;
    // --mask-image: when set (width * height), only its non-zero pixels are compared, within `mask`.
    std::vector<uint8_t> maskImage;
    int maskImageWidth = 0, maskImageHeight = 0;
    std::string maskImageName;       // for messages
    // --object: only the pixels whose reference object.id is one of these ids (empty: no restriction).
    std::vector<uint32_t> objects;
    // The reference's object names (index = id - 1) for the report; compareFiles reads them from the
    // reference file's metadata (core/image_metadata.h) when this is empty.
    std::vector<std::string> objectNames;
};

// The rules on compare's settings that every front end applies (the command line, the Python
// module), written once; `name` is the setting as that front end spells it ("--exposure",
// "exposure"). Each throws core::Error (exit 2) naming it.
void checkHighlightThreshold(double fraction, const std::string& name); // in (0, 1]
void checkExposure(double stops, const std::string& name);              // finite, -64 .. 64
CompareOptions::Hdr parseHdr(const std::string& text, const std::string& name); // auto, on, off

// A mask image's keep vector: 1 where any channel is non-zero (NaN counts as zero). compareImages
// refuses (exit 2, naming the mask file) one whose size is not the images'.
std::vector<uint8_t> maskFromImage(const core::Image& image);

// None: no condition was given, nothing was judged (never read as a pass).
enum class Verdict { None, Pass, Warn, Fail };
const char* toString(Verdict verdict); // "NOT JUDGED", "PASS", "WARN", "FAIL"

// The per-pixel error the conditions read (p99, p999, over(T)) and the report's largest error: at
// each mask pixel, the largest |test - reference| over R, G and B (after --exposure).
struct PixelErrors {
    std::vector<float> sorted;       // the finite errors of the mask's pixels, ascending
    size_t nanPixels = 0;            // mask pixels whose error is NaN (a NaN or inf in either image)
    int worstX = -1, worstY = -1;    // the pixel of the largest finite error (first in row order), -1 = none
    double worst = 0;
    float worstRef[3] = {0, 0, 0}, worstTest[3] = {0, 0, 0};
    // numpy.percentile's default (linear between closest ranks); NaN when a pixel is NaN or none is kept.
    double percentile(double q) const;
    // The fraction of mask pixels whose error exceeds t; NaN as percentile.
    double fractionOver(double t) const;
};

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
    PixelErrors pixelErrors;
    double exposure = 0;             // stops applied before the metrics
    std::optional<HdrFlip> hdrFlip;  // HDR-FLIP of the unscaled images, when computed
    std::vector<uint32_t> objects;   // --object / --per-object: the object ids compared (empty = no restriction)
    std::vector<std::string> objectNames; // their names from the reference's metadata ("" when it has none)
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

// Two files read for comparing (only the channels `options.layer` needs), with the reference's
// object names. Errors as compareFiles; malformed names metadata is no error here (the pixels are
// fine): the names are empty and refNamesProblem says why, for what needs them (--object NAME).
struct ImagePair {
    core::Image ref, test;
    std::vector<std::string> refObjectNames;
    std::string refNamesProblem;
};
ImagePair readPair(const std::filesystem::path& ref, const std::filesystem::path& test, const CompareOptions& options);

// --object's items: object ids ("2", as object.id numbers them) or names of `names` ("sphere").
// Exit 2 naming `file` for an empty item, an unknown name, a name several objects share (the ids
// are listed: give ids), or (when names are known) an id past them that `shown` (the ids the
// reference's object.id holds) lacks. The objects a message lists are capped at 20.
std::vector<uint32_t> parseObjectItems(const std::vector<std::string>& items, const std::vector<std::string>& names,
                                       const std::string& file, const std::vector<uint32_t>& shown = {},
                                       const std::string& namesProblem = "");
// The same from --object's comma-separated list.
std::vector<uint32_t> parseObjectList(const std::string& list, const std::vector<std::string>& names,
                                      const std::string& file, const std::vector<uint32_t>& shown = {},
                                      const std::string& namesProblem = "");

// --per-object: one report per object the reference's object.id shows (those of options.objects
// only, when given), ascending id; each exactly compareImages with objects = {id}, so the highlight
// threshold is relative to that object's own maximum. Exit 2 naming the reference when it has no
// object.id layer.
std::vector<Report> compareEachObject(const core::Image& ref, const core::Image& test, const std::string& refName,
                                      const std::string& testName, const CompareOptions& options);

// The note compareImages adds to Report::notes when coverage.interior > 0 (what the pixels are, the
// first one): `diff`'s report says the same once, above its pairs, and leaves this note out there.
std::string interiorCoverageNote(const CoverageSplit& coverage);

struct Judgement; // cmp/condition.h

// The --json document: reference, test, width, height, pixels, mask, metrics (psnr null with
// "identical": true when mse == 0; hdr_flip, p99, p999 too), largest_error, coverage_mismatch and its
// split (coverage_silhouette, coverage_interior, ...), notes, layer, specular/diffuse analyses, and
// with a judgement the verdict and each condition's value.
std::string toJson(const Report& report, const Judgement* judgement = nullptr, int indent = 2);

// The stable one-screen summary, ending with a judgement in one line per condition and a last line
// "PASS", "WARN", "FAIL" or "NOT JUDGED (no --fail-on/--warn-on condition)".
std::string summary(const Report& report, const Judgement* judgement = nullptr);

// --per-object output. The JSON document: the whole image's report (not judged) with "per_object",
// one entry per object as toJson gives it (its "objects" naming it, its verdict and conditions), and
// "verdict", the worst of the objects' (NOT_JUDGED without conditions). The summary: the whole
// image's summary, then one table row per object and the verdict line.
std::string perObjectJson(const Report& whole, const std::vector<Report>& objects,
                          const std::vector<Judgement>& judgements, int indent = 2);
std::string perObjectSummary(const Report& whole, const std::vector<Report>& objects,
                             const std::vector<Judgement>& judgements);
// --batch output. The JSON document: "batch" (the file), "comparisons" (one toJson document each with
// its "name" first), "verdict" (the worst). The summary: one row per comparison and the verdict line.
std::string batchJson(const std::string& batchFile, const std::vector<std::string>& names,
                      const std::vector<Report>& reports, const std::vector<Judgement>& judgements, int indent = 2);
std::string batchSummary(const std::vector<std::string>& names, const std::vector<Report>& reports,
                         const std::vector<Judgement>& judgements);
// The worst verdict of several (FAIL > WARN > PASS > NOT JUDGED).
Verdict worstVerdict(const std::vector<Judgement>& judgements);

// Writes maps of a report made with keepMaps (atomically, any OpenImageIO format; 8-bit sRGB).
void writeHeatmap(const Report& report, const std::filesystem::path& file);
void writeSignedMap(const Report& report, const std::filesystem::path& file);
void writeMontage(const Report& report, const std::filesystem::path& file);
// The lost-energy map of an analysis through magma with a bar (atomically).
void writeLostEnergyMap(const LayerAnalysis& analysis, const std::filesystem::path& file);

} // namespace cmp
