// Bench jobs: rendering and comparing one sweep point, storing each result as it finishes,
// resuming, running jobs in parallel, merging shards.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "cmp/compare.h"
#include "core/error.h"
#include "core/image.h"
#include "core/image_metadata.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "core/progress.h"
#include "core/scene.h"
#include "core/texture.h"
#include "gl/render.h"
#include "bench_store.h"
#include "pipeline/bench.h"
#include "pipeline/render_modes.h"
#include "rt/embree_scene.h"
#include "rt/render.h"

namespace pipeline {
namespace {

using nlohmann::ordered_json;
using namespace store;
namespace fs = std::filesystem;

constexpr double kPi = std::numbers::pi;

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

BenchValue optionalNumber(const std::optional<double>& v) {
    if (!v || !std::isfinite(*v)) return std::monostate{};
    return *v;
}

// The peak pixel of the reference's specular luminance (Rec. 709), or -1 when there is none.
long long specularPeakPixel(const core::Frame& f) {
    long long best = -1;
    double bestLum = 0;
    for (size_t i = 0; i < f.pixelCount(); ++i) {
        const glm::vec3& s = f.specular[i];
        double lum = 0.2126 * s.r + 0.7152 * s.g + 0.0722 * s.b;
        if (lum > bestLum) {
            bestLum = lum;
            best = (long long)i;
        }
    }
    return best;
}

// What the peak-loss model needs about the object that carries the brightest highlight.
struct Subject {
    int object = -1;            // index into scene.objects
    double shininess = 0;
    std::optional<double> du, dv; // angular steps between neighbouring vertex normals (radians)
    double curvature = 1;       // kappa: how much faster N turns away from H than N turns (docs/bench.md)
};

Subject findSubject(const core::Scene& scene, const core::Frame& ref) {
    Subject s;
    long long peak = specularPeakPixel(ref);
    if (peak < 0 || ref.object[size_t(peak)] == 0) return s;
    s.object = int(ref.object[size_t(peak)]) - 1;
    const core::Object& obj = scene.objects[size_t(s.object)];
    int mat = obj.material;
    if (mat < 0 && !obj.mesh.materials.empty()) mat = int(obj.mesh.materials[0]);
    if (mat >= 0) s.shininess = scene.materials[size_t(mat)].shininess;
    if (obj.shape != core::Shape::Sphere || !obj.sphere) return s;
    // A UV sphere: `segments` steps of 2 pi / segments around (at the equator, the widest),
    // `rings` steps of pi / rings from pole to pole, as the loader kept them.
    s.du = 2 * kPi / obj.params.segments;
    s.dv = kPi / obj.params.rings;
    // Moving an arc alpha over the sphere turns N by alpha; the directions to the eye and to a
    // point light turn the other way by at most r alpha / D (D the nearest the surface gets to
    // them), and H, their bisector, by at most the mean of the two over cos(gamma), gamma the
    // half-angle between them (at the peak: the angle between N and the eye). So the angle
    // between N and H grows by at most kappa = 1 + (r / 2 D_eye + r / 2 D_light) / cos(gamma)
    // per radian (to first order; docs/bench.md, "peak-loss model").
    glm::vec3 c = glm::vec3(obj.sphere->worldFromObject * glm::vec4(obj.sphere->center, 1));
    glm::vec3 rx = glm::vec3(obj.sphere->worldFromObject * glm::vec4(obj.sphere->radius, 0, 0, 0));
    double r = glm::length(rx);
    double dEye = std::max(1e-6, double(glm::length(scene.camera.eye - c)) - r);
    double worstLight = 0;
    for (const core::Light& l : scene.lights) {
        if (l.type != core::LightType::Point && l.type != core::LightType::Spot) continue;
        double dl = std::max(1e-6, double(glm::length(l.position - c)) - r);
        worstLight = std::max(worstLight, r / (2 * dl));
    }
    glm::vec3 n = ref.normal[size_t(peak)];
    double cosGamma = 1;
    if (glm::length(n) > 0) {
        n = glm::normalize(n);
        glm::vec3 p = c + float(r) * n;
        cosGamma = glm::dot(n, glm::normalize(scene.camera.eye - p));
    }
    s.curvature = 1 + (r / (2 * dEye) + worstLight) / std::max(0.05, cosGamma);
    return s;
}

void addComparison(BenchRow& row, const std::string& prefix, const cmp::Report& rep) {
    row.set(prefix + "rmse", optionalNumber(rep.metrics.rmse));
    row.set(prefix + "flip", optionalNumber(rep.metrics.flip));
    row.set(prefix + "ssim", optionalNumber(rep.metrics.ssim));
    if (rep.specular && rep.specular->refEnergy > 0) {
        row.set(prefix + "specular_loss", rep.specular->loss);
        row.set(prefix + "highlights_missed", double(rep.specular->highlightsMissed));
        row.set(prefix + "highlights", double(rep.specular->highlights.size()));
        const cmp::Highlight* main = nullptr;
        for (const auto& h : rep.specular->highlights)
            if (!main || h.refPeak > main->refPeak) main = &h;
        row.set(prefix + "peak_loss", main && main->refPeak > 0 ? BenchValue(1 - main->testPeak / main->refPeak)
                                                                : BenchValue(std::monostate{}));
    } else {
        row.set(prefix + "specular_loss", std::monostate{});
        row.set(prefix + "highlights_missed", std::monostate{});
        row.set(prefix + "highlights", 0.0);
        row.set(prefix + "peak_loss", std::monostate{});
    }
    row.set(prefix + "coverage_mismatch", double(rep.coverageMismatch));
}

// The columns every row of a job starts with: which job, which sweep point.
void setJobCells(BenchRow& row, const BenchJob& job) {
    row.set("sweep", job.sweep);
    row.set("job", job.id);
    row.set("job_index", double(job.index));
    std::string roles;
    for (size_t p = 0; p < job.parameters.size(); ++p)
        roles += (p ? ";" : "") + job.parameters[p].first + ":" + job.roles[p];
    row.set("parameters", roles);
    for (size_t p = 0; p < job.parameters.size(); ++p) row.set(job.parameters[p].first, job.parameters[p].second);
}

// Where a stored job's file waits while the job runs again for its images: a hidden name, which no
// reader of jobs/*.json takes for a job.
fs::path asideJobFile(const fs::path& file) {
    return file.parent_path() / ("." + file.filename().string() + ".rerun");
}

// A job file moved aside by a run that was killed before the job was stored again goes back
// (its rows are the same; its images are checked as any stored job's); one left beside its
// rewritten file is removed.
void restoreAsideJobs(const fs::path& jobs, const std::vector<BenchJob>& mine) {
    for (const BenchJob& j : mine) {
        const fs::path file = jobs / (j.id + ".json"), aside = asideJobFile(file);
        std::error_code ec;
        if (!fs::is_regular_file(fs::symlink_status(aside, ec))) continue;
        if (fs::exists(fs::symlink_status(file, ec)))
            fs::remove(aside, ec);
        else
            fs::rename(aside, file, ec);
        if (ec) core::failEnvironment(aside.string() + ": cannot put the stored job back: " + ec.message());
    }
}

// Every row of a job carries the job's whole time (job_s), from t0 to now.
std::vector<BenchRow> withJobSeconds(std::vector<BenchRow> rows, std::chrono::steady_clock::time_point t0) {
    const double total = secondsSince(t0);
    for (BenchRow& r : rows) r.set("job_s", total);
    return rows;
}

double luminance(const glm::vec4& c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }

// A texture job (docs/bench.md "Texture suite"): the reference is the ray caster at 256 spp with
// every texture's min and mag filter nearest on level 0 (the box-filtered texture itself); each min
// filter (mag linear) is rendered once by the rasterizer (or the ray caster with GL's quad
// derivatives) and compared per band of distance over the interior pixels of the plane.
std::vector<BenchRow> runTextureJob(const BenchJob& job, bool rasterAvailable, int threads, const fs::path& imagesOut) {
    auto t0 = std::chrono::steady_clock::now();
    std::string display = job.sceneFile.string() + " [job " + job.id + "]";
    core::Scene scene = core::loadSceneFromText(job.sceneText, display, job.sceneFile.parent_path(), job.files.get());
    core::setImageSize(scene, job.width, job.height);
    const core::Texture* texture = nullptr; // the first textured material's: its size gives the footprint
    for (const core::Material& m : scene.materials)
        if (m.texture >= 0 && !texture) texture = &scene.textures[size_t(m.texture)];

    core::Scene refScene = scene;
    for (core::Texture& t : refScene.textures) {
        t.minFilter = core::Filter::Nearest;
        t.magFilter = core::Filter::Nearest;
        t.maxAnisotropy = 1;
        t.mips.clear();
    }
    rt::RenderOptions ro;
    ro.threads = threads;
    ro.progress = false;
    ro.shading = core::ShadingMode::Phong;
    ro.spp = kTextureReferenceSpp;
    rt::RenderStats refStats;
    core::Frame ref = rt::render(refScene, ro, &refStats);
    ro.spp = 1;
    core::Frame centres = rt::render(refScene, ro); // object, depth and uv at the pixel centres
    const std::vector<float> rho = core::texelFootprint(*texture, centres.uv, scene.width, scene.height);
    const int lastLevel = core::mipLevelCount(texture->width, texture->height) - 1; // its 1x1 level

    // Bands of equal width in log depth over the pixels whose 3x3 neighbourhood is all one object.
    const int w = scene.width, h = scene.height;
    std::vector<char> inside(centres.pixelCount(), 0);
    double dmin = INFINITY, dmax = 0;
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            const uint32_t id = centres.object[i];
            bool ok = id != 0 && centres.depth[i] > 0;
            for (int dy = -1; dy <= 1 && ok; ++dy)
                for (int dx = -1; dx <= 1 && ok; ++dx) ok = centres.object[size_t(y + dy) * size_t(w) + size_t(x + dx)] == id;
            inside[i] = ok;
            if (ok) dmin = std::min(dmin, double(centres.depth[i])), dmax = std::max(dmax, double(centres.depth[i]));
        }
    std::vector<int> band(centres.pixelCount(), -1);
    for (size_t i = 0; i < band.size(); ++i) {
        if (!inside[i]) continue;
        double t = dmax > dmin ? (std::log(centres.depth[i]) - std::log(dmin)) / (std::log(dmax) - std::log(dmin)) : 0;
        band[i] = std::clamp(int(t * kTextureBands), 0, kTextureBands - 1);
    }

    std::vector<BenchRow> rows;
    std::vector<std::pair<std::string, core::Frame>> tests; // each filter's render, for the job's images
    for (core::Filter filter : {core::Filter::Nearest, core::Filter::Linear, core::Filter::NearestMipmapNearest,
                                core::Filter::LinearMipmapNearest, core::Filter::NearestMipmapLinear,
                                core::Filter::LinearMipmapLinear}) {
        core::Scene t = scene;
        for (core::Texture& tex : t.textures) {
            tex.minFilter = filter;
            tex.magFilter = core::Filter::Linear;
            tex.maxAnisotropy = 1;
            tex.mips.clear();
            if (core::isMipmapped(filter)) core::buildMipmaps(tex);
        }
        core::Frame test;
        double ms = 0;
        if (rasterAvailable) {
            gl::RenderOptions go;
            go.shading = core::ShadingMode::Phong;
            gl::RenderStats gs;
            std::lock_guard<std::mutex> lock(glMutex());
            test = gl::render(t, go, &gs);
            ms = gs.drawSeconds * 1000;
        } else {
            rt::RenderOptions to = ro;
            to.lod = rt::Lod::Quad;
            rt::RenderStats ts;
            test = rt::render(t, to, &ts);
            ms = ts.renderSeconds * 1000;
        }
        // Per band, and over all bands (the last, "all"): squared error, luminance moments, depth, rho.
        struct Acc {
            double se = 0, n = 0, depth = 0, lo = INFINITY, hi = 0;
            double rs = 0, rs2 = 0, ts = 0, ts2 = 0;
            std::vector<float> rho;
        };
        std::vector<Acc> acc(kTextureBands + 1);
        for (size_t i = 0; i < band.size(); ++i) {
            if (band[i] < 0 || test.object[i] != centres.object[i]) continue;
            for (Acc* a : {&acc[size_t(band[i])], &acc[kTextureBands]}) {
                const glm::vec4 d = test.color[i] - ref.color[i];
                a->se += double(d.r) * d.r + double(d.g) * d.g + double(d.b) * d.b;
                a->n += 1;
                a->depth += centres.depth[i];
                a->lo = std::min(a->lo, double(centres.depth[i]));
                a->hi = std::max(a->hi, double(centres.depth[i]));
                const double lr = luminance(ref.color[i]), lt = luminance(test.color[i]);
                a->rs += lr, a->rs2 += lr * lr, a->ts += lt, a->ts2 += lt * lt;
                a->rho.push_back(rho[i]);
            }
        }
        for (int b = 0; b <= kTextureBands; ++b) {
            Acc& a = acc[size_t(b)];
            BenchRow row;
            setJobCells(row, job);
            row.set("kind", std::string(kTextureSweep));
            row.set("filter", std::string(core::filterName(filter)));
            row.set("band", b < kTextureBands ? BenchValue(double(b + 1)) : BenchValue(std::string("all")));
            row.set("raster", std::string(rasterAvailable ? "gl" : "ray-twin"));
            row.set("width", double(scene.width));
            row.set("height", double(scene.height));
            row.set("texture", texture->name);
            row.set("texture_size", std::to_string(texture->width) + "x" + std::to_string(texture->height));
            row.set("reference", "ray spp " + std::to_string(kTextureReferenceSpp) + " nearest level 0");
            row.set("pixels", a.n);
            if (a.n > 0) {
                std::nth_element(a.rho.begin(), a.rho.begin() + long(a.rho.size() / 2), a.rho.end());
                const double refVar = a.rs2 / a.n - (a.rs / a.n) * (a.rs / a.n);
                const double testVar = a.ts2 / a.n - (a.ts / a.n) * (a.ts / a.n);
                row.set("distance", a.depth / a.n);
                row.set("distance_min", a.lo);
                row.set("distance_max", a.hi);
                row.set("texels_per_pixel", double(a.rho[a.rho.size() / 2]));
                row.set("rmse", std::sqrt(a.se / (3 * a.n)));
                // Above 1: more contrast than the reference (aliasing); below 1: less (blur).
                row.set("contrast", refVar > 0 ? BenchValue(std::sqrt(std::max(0.0, testVar) / refVar))
                                               : BenchValue(std::monostate{}));
                // Where the numbers cannot tell the filters apart, the row says why.
                const double tpp = double(a.rho[a.rho.size() / 2]);
                std::string note;
                if (!(refVar > 0)) note = "reference flat: no texture detail to filter, rmse measures no filter";
                else if (core::isMipmapped(filter) && tpp >= double(1 << lastLevel))
                    note = "past the 1x1 mip level: every mipmapped filter returns the texture's mean";
                row.set("note", note);
            } else {
                for (const char* c : {"distance", "distance_min", "distance_max", "texels_per_pixel", "rmse", "contrast"})
                    row.set(c, std::monostate{});
                row.set("note", std::string("no pixels in the band"));
            }
            row.set("ray_ms", refStats.renderSeconds * 1000);
            row.set("raster_ms", ms);
            rows.push_back(std::move(row));
        }
        if (!imagesOut.empty()) tests.emplace_back(core::filterName(filter), std::move(test));
    }
    if (!imagesOut.empty()) {
        std::vector<JobImage> images = {{"reference", &ref}};
        for (const auto& [name, frame] : tests) images.push_back({name, &frame});
        writeJobImages(imagesOut, job.id, images, core::objectNames(scene));
    }
    return withJobSeconds(std::move(rows), t0);
}

} // namespace

std::vector<BenchRow> runBenchJob(const BenchJob& job, bool rasterAvailable, int threads, const fs::path& imagesOut) {
    if (job.kind == kTextureSweep) return runTextureJob(job, rasterAvailable, threads, imagesOut);
    auto t0 = std::chrono::steady_clock::now();
    std::string display = job.sceneFile.string() + " [job " + job.id + "]";
    core::Scene scene = core::loadSceneFromText(job.sceneText, display, job.sceneFile.parent_path(), job.files.get());
    core::setImageSize(scene, job.width, job.height);

    // The diff job's renders and comparisons (pipeline/render_modes.h), the modes in row order.
    ModesOptions modes;
    modes.raster = rasterAvailable;
    modes.threads = threads;
    modes.modes = {core::ShadingMode::Flat, core::ShadingMode::Gouraud, core::ShadingMode::Phong};
    const std::vector<Render> renders = renderModes(scene, modes);
    if (!imagesOut.empty()) {
        std::vector<JobImage> images;
        for (const Render& r : renders) images.push_back({r.name, &r.frame});
        writeJobImages(imagesOut, job.id, images, core::objectNames(scene));
    }
    const cmp::CompareOptions co = modeCompareOptions(cmp::AnalysisOptions{}.threshold, false);
    std::vector<ModeComparison> comparisons = compareModes(renders, co);
    const Render& ref = renders.front();
    size_t rayPhong = 0;
    for (size_t i = 0; i < renders.size(); ++i)
        if (renders[i].name == "ray-phong") rayPhong = i;
    auto comparison = [&](size_t test, size_t against) {
        for (const ModeComparison& c : comparisons)
            if (c.test == test && c.against == against) return c.report;
        // With the twins the mode `phong` is the mesh reference itself: compared with itself.
        return compareRenders(renders[against], renders[test], co);
    };

    Subject subject = findSubject(scene, ref.frame);
    // What the exact reference traced, per object: "analytic torus", "mesh", ... ("; " between).
    std::string referenceGeometry;
    for (const core::Object& obj : scene.objects)
        referenceGeometry += (referenceGeometry.empty() ? "" : "; ") + std::string(rt::toString(rt::referenceGeometry(obj)));
    int angleFactor = scene.specularModel == core::SpecularModel::BlinnPhong ? 1 : 2;

    auto mrays = [](const Render& r) -> BenchValue {
        if (r.renderSeconds <= 0) return std::monostate{};
        return double(r.rays) / r.renderSeconds / 1e6;
    };

    std::vector<BenchRow> rows;
    for (size_t i = renders.size() - modes.modes.size(); i < renders.size(); ++i) {
        const core::ShadingMode mode = renders[i].shading;
        const double ms = renders[i].renderSeconds * 1000;
        cmp::Report vsExact = comparison(i, 0);
        cmp::Report vsMesh = comparison(i, rayPhong);

        BenchRow row;
        setJobCells(row, job);
        row.set("mode", std::string(core::toString(mode)));
        row.set("raster", std::string(rasterAvailable ? "gl" : "ray-twin"));
        row.set("specular_model",
                std::string(scene.specularModel == core::SpecularModel::BlinnPhong ? "blinn-phong" : "phong"));
        row.set("width", double(scene.width));
        row.set("height", double(scene.height));
        row.set("triangles", double(scene.triangleCount()));
        row.set("reference", referenceGeometry);
        row.set("subject", subject.object >= 0 ? BenchValue(double(subject.object)) : BenchValue(std::monostate{}));
        row.set("f", subject.object >= 0 ? BenchValue(subject.shininess) : BenchValue(std::monostate{}));
        if (subject.du && subject.dv) {
            double delta = std::max(*subject.du, *subject.dv);
            row.set("delta_deg", delta * 180 / kPi);
            row.set("curvature", subject.curvature);
            row.set("predicted_peak_loss", predictedPeakLoss(subject.shininess, delta, angleFactor));
            double b = boundPeakLoss(subject.shininess, *subject.du * subject.curvature,
                                     *subject.dv * subject.curvature, angleFactor);
            // When the nearest vertex may lie outside the highlight (its specular under the
            // highlight threshold), the test's peak inside the highlight has no bound below 1.
            row.set("bound_peak_loss", b >= 1 - co.analysis.threshold ? 1.0 : b);
        } else {
            for (const char* c : {"delta_deg", "curvature", "predicted_peak_loss", "bound_peak_loss"})
                row.set(c, std::monostate{});
        }
        addComparison(row, "", vsExact);
        addComparison(row, "mesh_", vsMesh);
        row.set("ray_mrays_s", mrays(ref));
        row.set("ray_phong_mrays_s", mrays(renders[rayPhong]));
        row.set("ray_ms", ref.renderSeconds * 1000);
        row.set("raster_ms", ms);
        rows.push_back(std::move(row));
    }
    return withJobSeconds(std::move(rows), t0);
}

BenchSummary runBench(const BenchSuite& suite, const BenchOptions& options) {
    if (options.jobs < 1) core::fail("--jobs " + std::to_string(options.jobs) + ": expected at least 1");
    std::vector<BenchJob> all = expandJobs(suite);
    std::vector<BenchJob> mine = shardJobs(all, options.shard);
    // Before any job runs: no file of the results may replace an input (a suite named
    // results.json in --out), directly or through a link.
    for (const char* f : {"manifest.json", "results.csv", "results.json", "report.html"})
        core::checkNotOverwritingInput(options.out / f);
    ensureFolder(options.out);
    ensureFolder(options.out / "jobs");
    ensureFolder(options.out / kImagesFolder); // before the workers, which each add their job's folder
    writeManifest(options.out, suite.name, all, options.shard);

    BenchSummary summary;
    summary.total = mine.size();
    restoreAsideJobs(options.out / "jobs", mine);
    std::set<std::string> done;
    for (const auto& s : readStoredJobs(options.out)) done.insert(s.id);
    // A stored job whose images are not all there (a PNG deleted, images.json damaged) runs again:
    // its rows come back the same and its images complete, as an uninterrupted run's.
    std::vector<const BenchJob*> todo;
    std::set<std::string> rerun; // stored, but run again for their images
    std::string firstIncomplete;
    for (const auto& j : mine) {
        std::string why;
        if (done.count(j.id) && (why = incompleteJobImages(options.out, j.id)).empty()) {
            ++summary.alreadyDone;
            continue;
        }
        if (!why.empty()) {
            if (rerun.empty()) firstIncomplete = why;
            rerun.insert(j.id);
        }
        todo.push_back(&j);
    }
    if (!rerun.empty())
        std::fprintf(stderr, "bench: running again %zu stored job%s whose images are incomplete (%s%s)\n", rerun.size(),
                     rerun.size() == 1 ? "" : "s", firstIncomplete.c_str(), rerun.size() == 1 ? "" : ", ...");

    bool raster = false;
    if (!todo.empty()) {
        const RasterChoice choice = chooseRaster(gl::Backend::Auto, options.forceRayTwins, "bench");
        raster = choice.available;
        summary.fallbackReason = choice.fallbackReason;
    } else if (options.forceRayTwins) {
        summary.fallbackReason = "ray twins asked for";
    }
    summary.raster = raster ? "gl" : "ray-twin";
    if (summary.alreadyDone > 0)
        std::fprintf(stderr, "bench: resuming: %zu of %zu jobs already stored in %s\n", summary.alreadyDone,
                     summary.total, (options.out / "jobs").string().c_str());

    int workers = std::max(1, std::min<int>(options.jobs, int(todo.size())));
    unsigned hw = std::max(1u, std::thread::hardware_concurrency());
    int threads = std::max(1, int(hw) / workers);
    std::atomic<size_t> next{0};
    std::atomic<bool> stop{false};
    std::exception_ptr firstError;
    std::mutex errorMutex;
    std::atomic<size_t> ran{0};
    {
        core::Progress progress("bench", todo.size());
        auto work = [&]() {
            while (!stop) {
                size_t i = next.fetch_add(1);
                if (i >= todo.size()) return;
                try {
                    const BenchJob& job = *todo[i];
                    // No longer stored until it is again, but moved aside, not removed: a failed run
                    // puts it back, and a kill leaves it to the next run to put back (restoreAsideJobs).
                    // Not replaced in place: the job file was read, and no output replaces an input.
                    const fs::path file = options.out / "jobs" / (job.id + ".json"), aside = asideJobFile(file);
                    const bool again = rerun.count(job.id) > 0;
                    if (again) {
                        std::error_code ec;
                        fs::rename(file, aside, ec);
                        if (ec) core::failEnvironment(file.string() + ": cannot move it aside to run the job again: " +
                                                      ec.message());
                    }
                    try {
                        std::vector<BenchRow> rows = runBenchJob(job, raster, threads, options.out);
                        writeTextAtomically(file, jobFileText(job, rows));
                    } catch (...) {
                        std::error_code ec;
                        if (again) fs::rename(aside, file, ec);
                        throw;
                    }
                    std::error_code ec;
                    if (again) fs::remove(aside, ec);
                    ++ran;
                    progress.advance();
                } catch (...) {
                    std::lock_guard<std::mutex> lock(errorMutex);
                    if (!firstError) firstError = std::current_exception();
                    stop = true;
                }
            }
        };
        std::vector<std::thread> pool;
        for (int w = 1; w < workers; ++w) pool.emplace_back(work);
        work();
        for (auto& t : pool) t.join();
        if (!firstError) progress.finish();
    }
    summary.ran = ran;
    if (firstError) std::rethrow_exception(firstError);

    // The report covers every job of this suite stored in the folder (other shards' too).
    std::set<std::string> ids;
    for (const auto& j : all) ids.insert(j.id);
    std::vector<BenchRow> rows;
    for (auto& s : readStoredJobs(options.out))
        if (ids.count(s.id))
            for (auto& r : s.rows) rows.push_back(std::move(r));
    writeBenchReport(rows, options.out, suite.name);
    return summary;
}

} // namespace pipeline
