// The physics `shadediff bench --quick` must show (issue 6, docs/bench.md "What the quick suite
// shows"). The quick suite runs once, through the executable as CI runs it, in SetUpTestSuite; every
// case reads its results. Registered by tests/pipe_bench.cmake as one CTest test, so that the
// suite is not run once per case.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/bench.h"
#include "test_support.h"

namespace fs = std::filesystem;
using pipeline::BenchRow;

namespace {

using testutil::readFile;

constexpr double kPi = 3.14159265358979323846;

std::string q(const std::string& s) { return "'" + s + "'"; }

// A series: one sweep, one light and specular model, one shininess; rows in triangle order.
struct Key {
    std::string sweep, light, model;
    double f = 0;
    bool operator<(const Key& o) const {
        return std::tie(sweep, light, model, f) < std::tie(o.sweep, o.light, o.model, o.f);
    }
};

std::string name(const Key& k) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s light=%s model=%s f=%g", k.sweep.c_str(), k.light.c_str(), k.model.c_str(),
                  k.f);
    return buf;
}

double num(const BenchRow& r, const std::string& column) {
    auto v = r.number(column);
    return v ? *v : std::nan("");
}

class BenchQuick : public testing::Test {
  protected:
    static void SetUpTestSuite() {
        out_ = fs::path(SHADEDIFF_BENCH_QUICK_OUT);
        std::error_code ec;
        fs::remove_all(out_, ec);
        fs::create_directories(out_.parent_path(), ec);
        // The default suite (found through SHADEDIFF_BENCH_DIR), reduced by --quick.
        std::string cmd = "SHADEDIFF_NO_PROGRESS=1 SHADEDIFF_BENCH_DIR=" + q(std::string(SHADEDIFF_SOURCE_DIR) + "/bench") +
                          " " + q(SHADEDIFF_EXE) + " bench --quick --out " + q(out_.string()) + " > " +
                          q(out_.string() + ".log") + " 2>&1";
        int status = std::system(cmd.c_str());
        exitCode_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        log_ = readFile(out_.string() + ".log");
        if (exitCode_ == 0) rows_ = pipeline::readBenchRows(out_);
        for (const BenchRow& r : rows_) {
            if (r.text("kind") == pipeline::kTextureSweep) {
                textureRows_.push_back(&r);
                continue;
            }
            shadingRows_.push_back(&r);
            Key k{r.text("sweep"), r.text("light"), r.text("model"), num(r, "f")};
            series_[k][r.text("mode")].push_back(&r);
        }
        for (auto& [k, modes] : series_)
            for (auto& [m, rs] : modes)
                std::sort(rs.begin(), rs.end(), [](const BenchRow* a, const BenchRow* b) {
                    return num(*a, "triangles") < num(*b, "triangles");
                });
    }
    void SetUp() override {
        ASSERT_EQ(exitCode_, 0) << "shadediff bench --quick failed:\n" << log_;
        ASSERT_FALSE(rows_.empty()) << log_;
    }
    static const std::vector<const BenchRow*>& rows(const Key& k, const std::string& mode) {
        return series_.at(k).at(mode);
    }

    static inline fs::path out_;
    static inline int exitCode_ = -1;
    static inline std::string log_;
    static inline std::vector<BenchRow> rows_;
    static inline std::vector<const BenchRow*> shadingRows_, textureRows_; // by the sweep's kind
    static inline std::map<Key, std::map<std::string, std::vector<const BenchRow*>>> series_;
};

TEST(BenchModel, PredictionAndBoundClosedForms) {
    // 1 - cos^f(m delta / 2): Blinn (m = 1) and Phong (m = 2, R.V turns twice as fast as N).
    EXPECT_NEAR(pipeline::predictedPeakLoss(1, kPi / 2, 1), 1 - std::cos(kPi / 4), 1e-15);
    EXPECT_NEAR(pipeline::predictedPeakLoss(64, 0.1, 2), 1 - std::pow(std::cos(0.1), 64), 1e-15);
    EXPECT_EQ(pipeline::predictedPeakLoss(64, kPi, 2), 1.0); // past 90 degrees nothing is left
    EXPECT_EQ(pipeline::predictedPeakLoss(64, 0, 2), 0.0);
    // The bound takes the cell's half-diagonal: a square cell is sqrt(2) times the edge midpoint.
    EXPECT_NEAR(pipeline::boundPeakLoss(16, 0.1, 0.1, 1), 1 - std::pow(std::cos(0.1 / std::sqrt(2.0)), 16), 1e-15);
    EXPECT_NEAR(pipeline::boundPeakLoss(16, 0.1, 0.05, 2), 1 - std::pow(std::cos(std::sqrt(0.0125)), 16), 1e-15);
    for (double f : {1.0, 4.0, 64.0, 1024.0})
        for (double d : {0.01, 0.1, 0.5})
            EXPECT_GE(pipeline::boundPeakLoss(f, d, d, 1), pipeline::predictedPeakLoss(f, d, 1));
}

TEST_F(BenchQuick, RanEveryJobWithOpenGL) {
    // 2 lights x 2 specular models x 3 shininesses x 5 sphere meshes, 2 shininesses x 4 plane grids.
    std::set<std::string> jobs, textureJobs;
    for (const BenchRow* t : textureRows_) textureJobs.insert(t->text("job"));
    for (const BenchRow* t : shadingRows_) {
        const BenchRow& r = *t;
        jobs.insert(r.text("job"));
        ASSERT_EQ(r.text("raster"), "gl") << "no OpenGL context (Mesa's EGL llvmpipe is needed); the bench fell "
                                             "back to the ray caster's twins:\n"
                                          << log_;
        EXPECT_EQ(num(r, "width"), 128);
        EXPECT_EQ(num(r, "height"), 96);
    }
    EXPECT_EQ(jobs.size(), 68u);
    EXPECT_EQ(shadingRows_.size(), 3 * jobs.size());
    // Texture sweeps: 2 checker frequencies, 2 photo repeats; 6 filters x (4 bands + all) each.
    EXPECT_EQ(textureJobs.size(), 4u);
    EXPECT_EQ(textureRows_.size(), textureJobs.size() * 6 * (pipeline::kTextureBands + 1));
    for (const BenchRow* r : textureRows_) {
        EXPECT_EQ(r->text("raster"), "gl") << log_;
        EXPECT_EQ(num(*r, "width"), 128);
    }
    for (const char* f : {"results.csv", "results.json", "report.html", "manifest.json"})
        EXPECT_TRUE(fs::is_regular_file(out_ / f)) << f;
    std::string csv = readFile(out_ / "results.csv");
    EXPECT_EQ(size_t(std::count(csv.begin(), csv.end(), '\n')), rows_.size() + 1);
}

// Gouraud's error against the exact reference falls as the mesh is refined. On the UV sphere every
// doubling of segments and rings keeps the coarser mesh's vertices (nested grids), and flip and
// rmse fall at every step; on the plane, a grid whose vertices first reach into the spot cone
// smears it over their fans, so only the finest grid is required to be the best.
TEST_F(BenchQuick, GouraudErrorFallsAsTessellationRises) {
    size_t checked = 0;
    for (const auto& [k, modes] : series_) {
        const auto& g = rows(k, "gouraud");
        ASSERT_GE(g.size(), 4u) << name(k);
        for (const char* metric : {"flip", "rmse"}) {
            for (size_t i = 0; i + 1 < g.size(); ++i) {
                if (k.sweep == "sphere") {
                    EXPECT_LT(num(*g[i + 1], metric), num(*g[i], metric))
                        << name(k) << " " << metric << " at " << num(*g[i], "triangles") << " -> "
                        << num(*g[i + 1], "triangles") << " triangles";
                }
                EXPECT_LT(num(*g.back(), metric), num(*g[i], metric)) << name(k) << " " << metric;
            }
            ++checked;
        }
        // The highlight measures: the finest mesh loses least (specular_loss by its size: a mesh
        // coarser than the highlight can also gain energy, a negative loss).
        for (size_t i = 0; i + 1 < g.size(); ++i) {
            EXPECT_LT(num(*g.back(), "peak_loss"), num(*g[i], "peak_loss")) << name(k);
            EXPECT_LT(std::abs(num(*g.back(), "specular_loss")), std::abs(num(*g[i], "specular_loss"))) << name(k);
        }
    }
    EXPECT_EQ(checked, 2 * series_.size());
    EXPECT_EQ(series_.size(), 14u); // 12 sphere series, 2 plane series
}

// At a fixed mesh a shinier highlight is narrower, so the same vertex spacing loses more of it:
// peak_loss and specular_loss rise with f. (Whole-image flip and rmse do not: the highlight's area
// shrinks as 1/f, so its error is averaged over fewer pixels; docs/bench.md.) specular_loss is an
// energy balance, so it is compared only where the cells are no larger than the f = 64 highlight
// (sphere delta <= 11.25 degrees); coarser, a vertex inside a narrow highlight spreads it over its
// whole fan and Gouraud can come out brighter than the reference.
TEST_F(BenchQuick, GouraudLossGrowsWithShininess) {
    std::map<std::tuple<std::string, std::string, std::string, double>, std::map<double, const BenchRow*>> byMesh;
    for (const auto& [k, modes] : series_)
        for (const BenchRow* r : rows(k, "gouraud"))
            byMesh[{k.sweep, k.light, k.model, num(*r, "triangles")}][k.f] = r;
    size_t pairs = 0;
    for (const auto& [mesh, byF] : byMesh) {
        ASSERT_GE(byF.size(), 2u);
        std::string where = std::get<0>(mesh) + " light=" + std::get<1>(mesh) + " model=" + std::get<2>(mesh) +
                            " triangles=" + std::to_string(int(std::get<3>(mesh)));
        for (auto lo = byF.begin(), hi = std::next(lo); hi != byF.end(); ++lo, ++hi) {
            double a = num(*lo->second, "peak_loss"), b = num(*hi->second, "peak_loss");
            // Both may be total (1 up to float rounding): then they tie.
            if (a < 0.999) {
                EXPECT_LT(a, b) << where << " f=" << lo->first << " -> " << hi->first;
            } else {
                EXPECT_GE(b, 0.999) << where;
            }
            bool resolved = std::get<0>(mesh) != "sphere" || num(*lo->second, "delta_deg") <= 11.25 + 1e-9;
            if (resolved) {
                double sa = num(*lo->second, "specular_loss"), sb = num(*hi->second, "specular_loss");
                if (sa < 0.999) {
                    EXPECT_LT(sa, sb) << where << " specular_loss f=" << lo->first << " -> " << hi->first;
                }
            }
            ++pairs;
        }
    }
    EXPECT_GE(pairs, 30u);
    // And so the mesh Gouraud needs grows with f (the headline table's rows).
    for (const auto& [k, modes] : series_) {
        Key shinier = k;
        auto it = series_.upper_bound(k);
        if (it == series_.end() || it->first.sweep != k.sweep || it->first.light != k.light ||
            it->first.model != k.model)
            continue;
        shinier = it->first;
        auto needed = [&](const Key& s) {
            double n = INFINITY;
            for (auto r = rows(s, "gouraud").rbegin(); r != rows(s, "gouraud").rend(); ++r) {
                if (!(num(**r, "flip") < 0.05 && num(**r, "specular_loss") < 0.10)) break;
                n = num(**r, "triangles");
            }
            return n;
        };
        EXPECT_LE(needed(k), needed(shinier)) << name(k) << " vs " << name(shinier);
    }
}

// Raster Phong and the ray caster's phong on the same mesh interpolate the same normals per
// fragment; what is left is float32 rounding of two independent pipelines (docs/bench.md): rmse
// at most 1e-5 and flip at most 1e-4 on every job whose coverage agrees (3e-4 where a few
// silhouette pixels differ: flip's filters carry them past the mask), far below Gouraud's error.
TEST_F(BenchQuick, PhongRasterMatchesRayPhongOnTheSameMesh) {
    double worstRmse = 0, worstFlip = 0, worstLoss = 0;
    for (const auto& [k, modes] : series_) {
        const auto& p = rows(k, "phong");
        const auto& g = rows(k, "gouraud");
        for (size_t i = 0; i < p.size(); ++i) {
            worstRmse = std::max(worstRmse, num(*p[i], "mesh_rmse"));
            worstFlip = std::max(worstFlip, num(*p[i], "mesh_flip"));
            if (p[i]->number("mesh_specular_loss"))
                worstLoss = std::max(worstLoss, std::abs(num(*p[i], "mesh_specular_loss")));
            EXPECT_LE(num(*p[i], "mesh_rmse"), 1e-5) << name(k) << " triangles " << num(*p[i], "triangles");
            double flipBound = num(*p[i], "mesh_coverage_mismatch") == 0 ? 1e-4 : 3e-4;
            EXPECT_LE(num(*p[i], "mesh_flip"), flipBound) << name(k) << " triangles " << num(*p[i], "triangles");
            EXPECT_EQ(num(*p[i], "mesh_highlights_missed"), 0) << name(k);
            // Gouraud on the same mesh is far from ray phong: the error is the shading's.
            EXPECT_GT(num(*g[i], "mesh_flip"), 10 * num(*p[i], "mesh_flip")) << name(k);
        }
    }
    EXPECT_LE(worstLoss, 1e-3);
    std::printf("phong raster vs ray phong, worst over the quick suite: rmse %.3g, flip %.3g, |specular_loss| %.3g\n",
                worstRmse, worstFlip, worstLoss);
}

// Gouraud's measured peak loss never exceeds the interpolation bound 1 - cos^f(m kappa rho)
// (docs/bench.md "Peak-loss model"): rho the half-diagonal of a grid cell, kappa the curvature
// factor of a finite light and eye. The bound is at most 1; where the nearest vertex may fall out
// of the highlight it is 1 by construction, so the test also counts the rows where it says more.
TEST_F(BenchQuick, GouraudPeakLossWithinTheInterpolationBound) {
    size_t rowsChecked = 0, informative = 0, overPrediction = 0;
    double tightest = 0; // measured / bound, over the informative rows
    for (const auto& [k, modes] : series_) {
        if (k.sweep != "sphere") continue;
        for (const BenchRow* r : rows(k, "gouraud")) {
            double loss = num(*r, "peak_loss"), pred = num(*r, "predicted_peak_loss"),
                   bound = num(*r, "bound_peak_loss");
            ASSERT_TRUE(std::isfinite(loss) && std::isfinite(pred) && std::isfinite(bound)) << name(k);
            // The model's inputs, as the suite sets them.
            double segments = num(*r, "segments");
            EXPECT_NEAR(num(*r, "delta_deg"), 360 / segments, 1e-9);
            EXPECT_NEAR(pred, pipeline::predictedPeakLoss(k.f, 2 * kPi / segments, k.model == "phong" ? 2 : 1), 1e-12);
            EXPECT_LE(loss, bound + 1e-12) << name(k) << " segments " << segments << ": measured " << loss
                                           << ", prediction " << pred << ", bound " << bound;
            ++rowsChecked;
            if (bound < 0.9) {
                ++informative;
                tightest = std::max(tightest, loss / bound);
            }
            if (loss > pred) ++overPrediction;
        }
    }
    EXPECT_EQ(rowsChecked, 60u);
    EXPECT_GE(informative, 20u);
    // The bound is not vacuous: somewhere the measured loss comes within 2x of it.
    EXPECT_GT(tightest, 0.5);
    // And the edge-midpoint prediction alone is not a bound: the peak can sit mid-cell.
    EXPECT_GT(overPrediction, 0u);
    std::printf("peak loss: %zu rows, %zu with a bound under 0.9, largest measured/bound %.2f, %zu above the "
                "edge-midpoint prediction\n",
                rowsChecked, informative, tightest, overPrediction);
}

TEST_F(BenchQuick, ReportHasThePlotsAndTheHeadlineTable) {
    std::string html = readFile(out_ / "report.html");
    EXPECT_NE(html.find("Triangles needed for flip &lt; 0.05 and |specular_loss| &lt; 10%"), std::string::npos);
    EXPECT_NE(html.find("Gouraud's peak highlight loss against the worst-case prediction"), std::string::npos);
    // 5 panels (4 sphere, 1 plane) x 3 metrics x 3 modes of error plots, 4 peak-loss plots; texture:
    // 4 sweep points x (rmse, contrast) against distance, 2 sweeps x (all, far band) against frequency.
    size_t svgs = 0;
    for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
    EXPECT_EQ(svgs, 5u * 3 * 3 + 4 + 4 * 2 + 2 * 2);
    EXPECT_NE(html.find("Texture filtering against a 256-spp reference"), std::string::npos);
    EXPECT_NE(html.find("texture-checker, squares=4: rmse"), std::string::npos);
    EXPECT_NE(html.find("texture-photo: rmse, far band (band 4)"), std::string::npos);
    EXPECT_NE(html.find("gouraud: flip"), std::string::npos);
    EXPECT_NE(html.find("(log)"), std::string::npos);
}

// A suite of texture sweeps alone (its rows, reported again) gets the texture section and none of
// the shading ones; the far-band table marks each row's least rmse and keys its columns; no plot's
// legend is narrower than its longest filter name.
TEST_F(BenchQuick, TextureOnlyReportHasOnlyTheTextureSection) {
    std::vector<BenchRow> texture;
    for (const BenchRow* r : textureRows_) texture.push_back(*r);
    ASSERT_FALSE(texture.empty());
    const fs::path dir = out_.parent_path() / "bench_texture_only";
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir);
    pipeline::writeBenchReport(texture, dir, "texture only");
    const std::string html = readFile(dir / "report.html");
    EXPECT_NE(html.find("Texture filtering against a 256-spp reference"), std::string::npos);
    for (const char* absent : {"Triangles needed", "Error against triangle count", "Gouraud's peak", "Reference geometry",
                               "Raster images: ."})
        EXPECT_EQ(html.find(absent), std::string::npos) << absent;
    EXPECT_NE(html.find("Raster images: OpenGL rasterizer"), std::string::npos);
    EXPECT_NE(html.find("<b>NML</b> <code>nearest_mipmap_linear</code>"), std::string::npos);
    EXPECT_NE(html.find("rmse favours blur"), std::string::npos);
    // Each job's least far-band rmse is bold in the table.
    std::map<std::string, double> best;
    const std::string far = std::to_string(pipeline::kTextureBands);
    for (const BenchRow& r : texture)
        if (r.text("band") == far) best[r.text("job")] = std::min(best.count(r.text("job")) ? best[r.text("job")] : 1e9, num(r, "rmse"));
    ASSERT_EQ(best.size(), 4u);
    for (const auto& [job, e] : best) {
        char cell[48];
        std::snprintf(cell, sizeof cell, "<td><b>%.3f</b> (", e);
        EXPECT_NE(html.find(cell), std::string::npos) << job << ": " << cell;
    }
    // Legends: the longest label ends inside its SVG (at 6 px a character, the font's upper bound).
    size_t legends = 0;
    for (size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) {
        const size_t end = html.find("</svg>", at);
        const double width = std::stod(html.substr(html.find("width='", at) + 7));
        const std::string label = ">nearest_mipmap_linear</text>";
        const size_t t = html.rfind("<text x='", html.find(label, at));
        if (html.find(label, at) > end) continue;
        const double x = std::stod(html.substr(t + 9));
        EXPECT_GE(width, x + 6 * 21) << "legend cut off in the SVG at " << at;
        ++legends;
    }
    EXPECT_EQ(legends, 4u * 2 + 2 * 2);
}

} // namespace

namespace {

// The mipmap physics (docs/bench.md "Texture suite"): on the checker, in the far distance band
// (many texels a pixel), linear_mipmap_linear is closer to the 256-spp reference than linear,
// which aliases there (contrast above the reference's), while near the eye (band 1, texels/pixel
// about 1 or below) the two filters sample the same level and agree. Also what the bands are:
// distance grows and the footprint grows with it.
TEST_F(BenchQuick, TrilinearBeatsLinearFarAwayOnTheChecker) {
    std::map<std::string, std::map<std::string, std::map<std::string, const BenchRow*>>> byJob; // job, filter, band
    for (const BenchRow* r : textureRows_) byJob[r->text("job")][r->text("filter")][r->text("band")] = r;
    const std::string far = std::to_string(pipeline::kTextureBands);
    size_t checked = 0;
    for (const auto& [job, byFilter] : byJob) {
        const BenchRow& any = *byFilter.begin()->second.begin()->second;
        for (const auto& [filter, byBand] : byFilter) {
            ASSERT_EQ(byBand.size(), size_t(pipeline::kTextureBands + 1)) << job << " " << filter;
            for (int b = 1; b < pipeline::kTextureBands; ++b) {
                const BenchRow& nearer = *byBand.at(std::to_string(b));
                const BenchRow& farther = *byBand.at(std::to_string(b + 1));
                EXPECT_LT(num(nearer, "distance"), num(farther, "distance")) << job;
                EXPECT_LT(num(nearer, "texels_per_pixel"), num(farther, "texels_per_pixel")) << job;
                EXPECT_GT(num(nearer, "pixels"), 0) << job;
            }
        }
        // The far band lies above the texture's 1 x 1 level (where every mipmapped filter would
        // return the mean and tie), and no band is noted as untrustworthy.
        const std::string size = any.text("texture_size");
        const double side = std::max(std::stod(size), std::stod(size.substr(size.find('x') + 1)));
        EXPECT_LT(num(*byFilter.at("linear_mipmap_linear").at(far), "texels_per_pixel"), side / 2) << job;
        for (const auto& [filter, byBand] : byFilter)
            for (const auto& [band, r] : byBand) EXPECT_EQ(r->text("note"), "") << job << " " << filter << " " << band;
        if (any.text("sweep") != "texture-checker") continue;
        const BenchRow& lin = *byFilter.at("linear").at(far);
        const BenchRow& lml = *byFilter.at("linear_mipmap_linear").at(far);
        // There the four mipmapped filters differ (measured: rmse 0.09 .. 0.32 at 128 x 96).
        double lo = INFINITY, hi = 0;
        for (const char* f : {"nearest_mipmap_nearest", "linear_mipmap_nearest", "nearest_mipmap_linear", "linear_mipmap_linear"})
            lo = std::min(lo, num(*byFilter.at(f).at(far), "rmse")), hi = std::max(hi, num(*byFilter.at(f).at(far), "rmse"));
        EXPECT_GT(hi - lo, 0.02) << job << ": the mipmapped filters tie in the far band";
        std::printf("%s squares=%s far band (%.3g texels/pixel): rmse linear %.4f (contrast %.2f), "
                    "linear_mipmap_linear %.4f (contrast %.2f)\n",
                    job.c_str(), any.text("squares").c_str(), num(lin, "texels_per_pixel"), num(lin, "rmse"),
                    num(lin, "contrast"), num(lml, "rmse"), num(lml, "contrast"));
        EXPECT_GT(num(lin, "texels_per_pixel"), 4) << job << ": the far band is not minified";
        EXPECT_LT(num(lml, "rmse"), num(lin, "rmse")) << job << ": mipmapping did not lower the far error";
        ++checked;
    }
    EXPECT_EQ(checked, 2u);
}

} // namespace
