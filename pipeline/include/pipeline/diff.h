#pragma once
// The `diff` job: the ray-traced reference (`exact`) against the rasterizer's phong, gouraud and
// flat images (the ray caster's twins when no GL context can be made), each compared with
// cmp::compareImages, with report.html, report.json, images and maps written to one folder.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmp/compare.h"
#include "cmp/condition.h"
#include "core/image.h"
#include "core/scene.h"
#include "gl/render.h"
#include "pipeline/render_modes.h"

namespace pipeline {

// An image made elsewhere (`diff --test NAME=FILE`, docs/cli.md): compared as our renders are.
struct ExternalTest {
    std::string name;                // the report's name for it: [A-Za-z0-9_.-]+, none of ours
    std::filesystem::path file;      // any image core::readImage reads, at the scene's size
};

struct DiffOptions {
    std::filesystem::path out;       // output folder (created); must be writable (exit 3)
    int spp = 1;                     // reference samples per pixel (a square)
    gl::Backend backend = gl::Backend::Auto;
    bool againstRayPhong = true;     // also compare each raster image against ray `phong`
    bool progress = true;            // bars on stderr when it is a terminal
    double highlightThreshold = cmp::AnalysisOptions{}.threshold; // fraction of the reference's max specular luminance
    std::vector<ExternalTest> tests; // external images, compared after our own tests
    // `diff --shader NAME=FILE.glsl`: the rasterizer's phong with the user's lighting function
    // (docs/external.md), one test each; needs a GL context (exit 3 without one).
    std::vector<ExternalTest> shaders;
    bool ownTests = true;            // false: only the external tests (no raster phong/gouraud/flat)
    // --fail-on / --warn-on: each judges the comparisons its scope names (a test, "raster-gouraud",
    // or one comparison, "raster-gouraud-vs-reference"; none = every comparison).
    std::vector<cmp::Condition> conditions;
};

// One comparison: test `test` against reference `against`.
struct DiffEntry {
    std::string test;                // Render::name of the test
    std::string against;             // Render::name of the reference ("reference" or "ray-phong")
    cmp::Report report;              // mask interior, all six metrics, specular/diffuse analyses
    cmp::Judgement judgement;        // the conditions that apply to it (verdict None without any)
    std::string heatmapFile, signedFile, specularLossFile, diffuseLossFile; // relative to out ("" = none)
};

struct DiffResult {
    std::string scene;               // the scene file as given
    int width = 0;
    int height = 0;
    bool rasterAvailable = true;     // false: the ray caster's twins were used
    std::string fallbackReason;      // why no GL context (when rasterAvailable is false)
    // What the reference traces for each object (object id - 1): "analytic sphere", "analytic
    // torus", "analytic cylinder" or "mesh" (per-pixel Phong on the mesh's interpolated normals).
    std::vector<std::string> referenceGeometry;
    std::vector<std::string> objectNames; // core::objectNames of the scene, stored in every EXR written
    std::string glDriver;            // gl::driverText of the GL driver that drew (when rasterAvailable)
    std::vector<Render> renders;     // reference first
    std::vector<DiffEntry> entries;
    cmp::Verdict verdict = cmp::Verdict::None; // the worst of the entries' verdicts
    std::filesystem::path html, json; // written files (empty from computeDiff)
    std::vector<std::filesystem::path> inputs; // the scene's files (core::Scene::inputs): never overwritten
};

// The whole job: computeDiff, then the report written to options.out. Throws core::Error (exit 2
// bad scene/options, 3 output folder not writable).
DiffResult runDiff(const core::Scene& scene, const std::string& sceneName, const DiffOptions& options);

// The job without its files (options.out unused): the checks, renders (the render-modes core,
// pipeline/render_modes.h), comparisons and judgement.
DiffResult computeDiff(const core::Scene& scene, const std::string& sceneName, const DiffOptions& options);

// How many of the scene's mesh vertices each pixel of `reference` sees (width * height, row 0 at
// the top): the distinct vertex positions of every object's mesh (the triangles the rasterizer
// draws, analytic shapes tessellated), projected with the camera's clip-from-world matrix, each
// counted at the pixel it falls in when it is visible there: the reference shows that object at
// that pixel (object.id), at a view depth that is not cmp::surfacesApart from the vertex's.
// computeDiff gives it to the highlight analysis of the per-vertex tests (Gouraud).
std::vector<uint32_t> visibleVertexCounts(const core::Scene& scene, const core::Frame& reference);

// The stdout summary table (one row per entry).
std::string diffSummary(const DiffResult& result);

// The report files (report.html with PNGs beside it, report.json, reference/test EXRs).
void writeDiffReport(const DiffResult& result, const DiffOptions& options);

} // namespace pipeline
