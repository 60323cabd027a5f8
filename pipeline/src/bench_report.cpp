// Bench results: results.csv, results.json and report.html with inline SVG plots written here
// (log axes, legends), and the headline table of the triangles each mode needs.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench_store.h"
#include "core/error.h"
#include "core/image.h"
#include "pipeline/bench.h"
#include "report_text.h"

namespace pipeline {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr double kPi = 3.14159265358979323846;
// Headline criteria (issue 6): the mesh is fine enough when both hold, vs the exact reference.
constexpr double kFlipTarget = 0.05;
constexpr double kSpecularLossTarget = 0.10;
// Values at or below this are drawn on the floor of a log axis (an exact match has error 0).
constexpr double kLogFloor = 1e-6;

const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};



std::string csvCell(const BenchValue& v) {
    if (std::holds_alternative<std::monostate>(v)) return "";
    if (std::holds_alternative<double>(v)) return report::fmt("%.10g", std::get<double>(v));
    const std::string& s = std::get<std::string>(v);
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
}

std::vector<std::string> columnsOf(const std::vector<BenchRow>& rows) {
    std::vector<std::string> cols;
    std::set<std::string> seen;
    for (const auto& r : rows)
        for (const auto& [k, v] : r.cells)
            if (seen.insert(k).second) cols.push_back(k);
    return cols;
}

void writeText(const fs::path& file, const std::string& text) { core::writeTextFile(file, text); }

// ---- SVG charts -------------------------------------------------------------------------------

struct Series {
    std::string label;
    std::vector<std::pair<double, double>> points; // (x, y), drawn in x order
    std::vector<std::string> links;                // per point: the anchor of its images ("" none), or empty
    std::string color;
    bool dashed = false;
    bool markers = true;
    bool line = true;
};

struct Axis {
    bool log = true;
    double lo = 0, hi = 1; // data range (log10 for log axes)
    std::string label;
};

Axis makeAxis(const std::vector<double>& values, bool log, const std::string& label, std::optional<double> fixedLo,
              std::optional<double> fixedHi) {
    Axis a;
    a.log = log;
    a.label = label;
    double lo = 1e300, hi = -1e300;
    for (double v : values) {
        if (!std::isfinite(v)) continue;
        if (log) v = std::log10(std::max(std::abs(v), kLogFloor)); // negatives are drawn at their magnitude
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    if (lo > hi) lo = 0, hi = 1;
    if (log) {
        lo = std::floor(lo + 1e-9);
        hi = std::ceil(hi - 1e-9);
        if (hi <= lo) hi = lo + 1;
    } else {
        if (hi <= lo) hi = lo + 1;
        double pad = 0.05 * (hi - lo);
        lo -= pad;
        hi += pad;
    }
    if (fixedLo) a.lo = *fixedLo; else a.lo = lo;
    if (fixedHi) a.hi = *fixedHi; else a.hi = hi;
    return a;
}

double axisT(const Axis& a, double v) {
    if (a.log) v = std::log10(std::max(v, kLogFloor));
    return (v - a.lo) / (a.hi - a.lo);
}

std::string tickLabel(double e) { // 10^e
    if (e >= 0 && e <= 4) return report::fmt("%.0f", std::pow(10.0, e));
    if (e < 0 && e >= -3) return report::fmt("%g", std::pow(10.0, e));
    return "1e" + report::fmt("%.0f", e);
}

std::string svgChart(const std::string& title, const Axis& x, const Axis& y, const std::vector<Series>& series) {
    // The legend's margin fits its longest label (about 6 px a character at font-size 10), so a
    // filter name such as nearest_mipmap_linear is never cut off.
    size_t longest = 0;
    for (const auto& se : series) longest = std::max(longest, se.label.size());
    const int ml = 58, mr = std::max(112, 34 + 6 * int(longest)), mt = 26, mb = 42, pw = 250, h = 270;
    const int w = ml + pw + mr, ph = h - mt - mb;
    auto px = [&](double v) { return ml + axisT(x, v) * pw; };
    auto py = [&](double v) { return mt + (1 - axisT(y, v)) * ph; };
    std::ostringstream s;
    s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h << "' viewBox='0 0 " << w << " "
      << h << "' font-family='sans-serif' font-size='10'>\n";
    s << "<rect x='0' y='0' width='" << w << "' height='" << h << "' fill='white'/>\n";
    s << "<text x='" << ml + pw / 2 << "' y='15' text-anchor='middle' font-size='12' font-weight='bold'>"
      << report::htmlEscape(title) << "</text>\n";
    // Grid and ticks.
    auto ticks = [&](const Axis& a, bool isX) {
        std::vector<std::pair<double, bool>> t; // value in data units, major?
        if (a.log) {
            for (int e = int(std::floor(a.lo)); e <= int(std::ceil(a.hi)); ++e)
                for (int m = 1; m <= 9; ++m) {
                    double v = m * std::pow(10.0, e);
                    double lv = std::log10(v);
                    if (lv < a.lo - 1e-9 || lv > a.hi + 1e-9) continue;
                    t.emplace_back(v, m == 1);
                }
        } else {
            double span = a.hi - a.lo;
            double step = std::pow(10.0, std::floor(std::log10(span / 5)));
            if (span / step > 10) step *= 2;
            if (span / step > 10) step *= 2.5;
            for (double v = std::ceil(a.lo / step) * step; v <= a.hi + 1e-12; v += step)
                t.emplace_back(std::abs(v) < 1e-9 * span ? 0.0 : v, true); // no "-0" from rounding
        }
        for (auto [v, major] : t) {
            if (isX) {
                double xx = px(v);
                s << "<line x1='" << xx << "' y1='" << mt << "' x2='" << xx << "' y2='" << mt + ph << "' stroke='"
                  << (major ? "#ccc" : "#eee") << "'/>\n";
                if (major)
                    s << "<text x='" << xx << "' y='" << mt + ph + 13 << "' text-anchor='middle'>"
                      << (a.log ? tickLabel(std::round(std::log10(v))) : report::fmt("%g", v)) << "</text>\n";
            } else {
                double yy = py(v);
                s << "<line x1='" << ml << "' y1='" << yy << "' x2='" << ml + pw << "' y2='" << yy << "' stroke='"
                  << (major ? "#ccc" : "#eee") << "'/>\n";
                if (major)
                    s << "<text x='" << ml - 4 << "' y='" << yy + 3 << "' text-anchor='end'>"
                      << (a.log ? tickLabel(std::round(std::log10(v))) : report::fmt("%g", v)) << "</text>\n";
            }
        }
    };
    ticks(x, true);
    ticks(y, false);
    s << "<rect x='" << ml << "' y='" << mt << "' width='" << pw << "' height='" << ph
      << "' fill='none' stroke='#333'/>\n";
    s << "<text x='" << ml + pw / 2 << "' y='" << h - 6 << "' text-anchor='middle'>" << report::htmlEscape(x.label)
      << (x.log ? " (log)" : "") << "</text>\n";
    s << "<text transform='translate(12," << mt + ph / 2 << ") rotate(-90)' text-anchor='middle'>"
      << report::htmlEscape(y.label) << (y.log ? " (log)" : "") << "</text>\n";
    // Data, clipped to the plot.
    static int clipId = 0;
    int id = ++clipId;
    s << "<clipPath id='c" << id << "'><rect x='" << ml << "' y='" << mt << "' width='" << pw << "' height='" << ph
      << "'/></clipPath>\n<g clip-path='url(#c" << id << ")'>\n";
    for (const auto& se : series) {
        std::vector<size_t> order(se.points.size());
        for (size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return se.points[a] < se.points[b]; });
        std::vector<std::pair<double, double>> pts;
        std::vector<std::string> links;
        for (size_t i : order) {
            pts.push_back(se.points[i]);
            links.push_back(i < se.links.size() ? se.links[i] : "");
        }
        // A log axis has no negative values: a negative one (a test brighter than the reference
        // for specular_loss) is drawn at its magnitude with a hollow marker.
        auto at = [&](double b) { return y.log ? std::abs(b) : b; };
        if (se.line && pts.size() > 1) {
            s << "<polyline fill='none' stroke='" << se.color << "' stroke-width='1.6'"
              << (se.dashed ? " stroke-dasharray='5,3'" : "") << " points='";
            for (auto [a, b] : pts) s << report::fmt("%.1f", px(a)) << "," << report::fmt("%.1f", py(at(b))) << " ";
            s << "'/>\n";
        }
        if (se.markers)
            for (size_t i = 0; i < pts.size(); ++i) {
                const auto [a, b] = pts[i];
                bool hollow = y.log && b < 0;
                // A point whose job has images links to them (the section "Images behind the points").
                if (!links[i].empty()) s << "<a href='#" << links[i] << "'>";
                s << "<circle cx='" << report::fmt("%.1f", px(a)) << "' cy='" << report::fmt("%.1f", py(at(b))) << "' r='"
                  << (hollow ? "3" : "2.6") << "' fill='" << (hollow ? "white" : se.color) << "' stroke='" << se.color
                  << "'><title>" << report::htmlEscape(se.label) << ": " << report::fmt("%.4g", a) << ", " << report::fmt("%.4g", b)
                  << (links[i].empty() ? "" : " (click: its images)") << "</title></circle>" << (links[i].empty() ? "" : "</a>") << "\n";
            }
    }
    s << "</g>\n";
    // Legend on the right.
    int ly = mt + 4;
    for (const auto& se : series) {
        int lx = ml + pw + 8;
        s << "<line x1='" << lx << "' y1='" << ly << "' x2='" << lx + 16 << "' y2='" << ly << "' stroke='" << se.color
          << "' stroke-width='2'" << (se.dashed ? " stroke-dasharray='4,2'" : "")
          << (se.line ? "" : " stroke-opacity='0'") << "/>";
        if (se.markers) s << "<circle cx='" << lx + 8 << "' cy='" << ly << "' r='2.6' fill='" << se.color << "'/>";
        s << "<text x='" << lx + 20 << "' y='" << ly + 3 << "'>" << report::htmlEscape(se.label) << "</text>\n";
        ly += 13;
        if (ly > h - mb) break;
    }
    s << "</svg>\n";
    return s.str();
}

// ---- grouping ----------------------------------------------------------------------------------

// The parameter columns of a row and their roles, from its "parameters" cell ("name:role;...").
std::vector<std::pair<std::string, std::string>> parameterRoles(const BenchRow& r) {
    std::vector<std::pair<std::string, std::string>> out;
    std::string spec = r.text("parameters");
    size_t start = 0;
    while (start < spec.size()) {
        size_t end = spec.find(';', start);
        if (end == std::string::npos) end = spec.size();
        std::string item = spec.substr(start, end - start);
        size_t colon = item.find(':');
        if (colon != std::string::npos) out.emplace_back(item.substr(0, colon), item.substr(colon + 1));
        start = end + 1;
    }
    return out;
}

std::string panelKey(const BenchRow& r) {
    std::string key = r.text("sweep");
    for (const auto& [c, role] : parameterRoles(r))
        if (role == "group") key += ", " + c + "=" + r.text(c);
    return key;
}

std::string seriesKey(const BenchRow& r) {
    for (const auto& [c, role] : parameterRoles(r))
        if (role == "shininess") return "f=" + r.text(c);
    return "f=" + r.text("f");
}

double seriesOrder(const BenchRow& r) { return r.number("f").value_or(0); }

// The smallest tested triangle count from which every larger tested count meets the targets.
std::optional<double> trianglesNeeded(std::vector<const BenchRow*> rows) {
    std::sort(rows.begin(), rows.end(), [](const BenchRow* a, const BenchRow* b) {
        return a->number("triangles").value_or(0) < b->number("triangles").value_or(0);
    });
    std::optional<double> needed;
    for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
        auto flip = (*it)->number("flip");
        auto loss = (*it)->number("specular_loss");
        // |loss|: a highlight too bright by 62% (flat's facets catching the light) misses the target
        // as much as one too dim.
        bool ok = flip && *flip < kFlipTarget && (!loss || std::fabs(*loss) < kSpecularLossTarget);
        if (!ok) break;
        needed = (*it)->number("triangles");
    }
    return needed;
}


// The texture sweeps' section: per sweep point, rmse and contrast against distance (one line per
// min filter); per sweep, rmse against the frequency parameter over all bands and in the far band.
void writeTextureSection(std::ostringstream& h, const std::vector<BenchRow>& rows) {
    std::vector<std::string> panels, sweeps;
    std::map<std::string, std::vector<const BenchRow*>> byPanel, bySweep;
    std::vector<std::string> filters;
    for (const BenchRow& r : rows) {
        if (r.text("kind") != kTextureSweep) continue;
        std::string panel = r.text("sweep");
        for (const auto& [c, role] : parameterRoles(r)) panel += ", " + c + "=" + r.text(c);
        if (!byPanel.count(panel)) panels.push_back(panel);
        byPanel[panel].push_back(&r);
        if (!bySweep.count(r.text("sweep"))) sweeps.push_back(r.text("sweep"));
        bySweep[r.text("sweep")].push_back(&r);
        if (std::find(filters.begin(), filters.end(), r.text("filter")) == filters.end()) filters.push_back(r.text("filter"));
    }
    if (panels.empty()) return;
    const std::string far = report::fmt("%.0f", kTextureBands);
    const std::string farName = "far band (band " + far + ")"; // the one name of the table and the plots
    // A filter's column key in the far-band table: its words' initials (nearest_mipmap_linear: NML).
    auto abbreviation = [](const std::string& f) {
        std::string a;
        for (size_t i = 0; i < f.size(); ++i)
            if (i == 0 || f[i - 1] == '_') a += char(std::toupper((unsigned char)f[i]));
        return a;
    };
    h << "<h2>Texture filtering against a " << kTextureReferenceSpp << "-spp reference</h2>\n"
         "<p class='note'>Reference: the ray caster at " << kTextureReferenceSpp << " samples a pixel with min and "
         "mag filter nearest on level 0 (the texture box-filtered over the pixel). Each min filter (mag linear) "
         "against it over the plane's interior pixels, in " << kTextureBands << " bands of equal width in log "
         "distance (band 1 nearest, band " << far << " the <em>far band</em>: the farthest pixels scored, which "
         "stops short of the horizon, where the plane's last pixel rows border the background and the mask drops "
         "them; see each band's distance_max in results.csv). Distance: view-space depth in scene units. rmse in "
         "linear RGB; contrast: the standard deviation of the test's luminance over the reference's in the band, "
         "above 1 where the filter aliases (sampling noise, moir&eacute;), below 1 where it blurs. texels/pixel: "
         "the band's median GL footprint rho.</p>\n";
    // Far-band table: filters by their keys (so it fits a 1280-px screen), the least rmse of each
    // row in bold, the notes under the table.
    h << "<h3>The " << farName << "</h3>\n<p class='note'>Each cell: rmse (contrast). <b>Bold</b>: the least rmse "
         "of the row (ties at the digits shown all bold). Key:";
    for (size_t k = 0; k < filters.size(); ++k)
        h << (k ? ", " : " ") << "<b>" << report::htmlEscape(abbreviation(filters[k])) << "</b> <code>" << report::htmlEscape(filters[k])
          << "</code>";
    h << ". rmse favours blur: a filter that averages the band towards its mean scores a low rmse while it removes "
         "most of the reference's contrast (contrast well below 1); where the mipmapped filters tie on rmse (the "
         "photograph) only contrast separates them. Read the two together.</p>\n";
    h << "<table><tr><th>sweep point</th><th>texels/pixel</th>";
    for (const auto& f : filters) h << "<th title='" << report::htmlEscape(f) << "'>" << report::htmlEscape(abbreviation(f)) << "</th>";
    h << "</tr>\n";
    std::vector<std::string> notedRows;
    for (const auto& panel : panels) {
        std::string tpp;
        std::map<std::string, const BenchRow*> cell;
        std::vector<std::string> notes; // why some numbers cannot tell the filters apart
        std::optional<double> best;
        for (const BenchRow* r : byPanel[panel]) {
            if (r->text("band") != far) continue;
            if (auto t = r->number("texels_per_pixel")) tpp = report::fmt("%.3g", *t);
            cell[r->text("filter")] = r;
            if (auto e = r->number("rmse"); e && (!best || *e < *best)) best = *e;
            const std::string note = r->text("note");
            if (!note.empty() && std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
        }
        h << "<tr><td class='l'>" << report::htmlEscape(panel) << "</td><td>" << tpp << "</td>";
        for (const auto& f : filters) {
            const BenchRow* r = cell.count(f) ? cell[f] : nullptr;
            auto e = r ? r->number("rmse") : std::nullopt;
            auto c = r ? r->number("contrast") : std::nullopt;
            const bool winner = e && best && report::fmt("%.3f", *e) == report::fmt("%.3f", *best);
            h << "<td>" << (winner ? "<b>" : "") << (e ? report::fmt("%.3f", *e) : std::string("&ndash;"))
              << (winner ? "</b>" : "") << " (" << (c ? report::fmt("%.2f", *c) : std::string("&ndash;")) << ")"
              << (r && !r->text("note").empty() ? " *" : "") << "</td>";
        }
        h << "</tr>\n";
        std::string joined;
        for (const auto& n : notes) joined += (joined.empty() ? "" : "; ") + n;
        if (!joined.empty()) notedRows.push_back(report::htmlEscape(panel) + ": " + report::htmlEscape(joined));
    }
    h << "</table>\n";
    if (!notedRows.empty()) {
        h << "<p class='note'>* The row's numbers cannot tell the filters apart:</p><ul class='note'>\n";
        for (const auto& n : notedRows) h << "<li>" << n << "</li>\n";
        h << "</ul>\n";
    }
    auto seriesOf = [&](const std::vector<const BenchRow*>& rs, const std::string& xColumn, const std::string& yColumn,
                        bool bandsOnly, const std::string& onlyBand) {
        std::vector<Series> list;
        for (size_t k = 0; k < filters.size(); ++k) {
            Series s;
            s.label = filters[k];
            s.color = kPalette[k % 10];
            for (const BenchRow* r : rs) {
                if (r->text("filter") != filters[k]) continue;
                if (bandsOnly && r->text("band") == "all") continue;
                if (!onlyBand.empty() && r->text("band") != onlyBand) continue;
                auto x = r->number(xColumn);
                auto y = r->number(yColumn);
                if (x && y) s.points.emplace_back(*x, *y);
            }
            list.push_back(s);
        }
        return list;
    };
    auto range = [](const std::vector<Series>& list, bool xs) {
        std::vector<double> v;
        for (const auto& s : list)
            for (auto [x, y] : s.points) v.push_back(xs ? x : y);
        return v;
    };
    h << "<h3>Error against distance</h3>\n";
    for (const auto& panel : panels) {
        h << "<div class='row'>\n";
        for (const char* column : {"rmse", "contrast"}) {
            std::vector<Series> list = seriesOf(byPanel[panel], "distance", column, true, "");
            Axis ax = makeAxis(range(list, true), true, "distance (scene units)", std::nullopt, std::nullopt);
            Axis ay = makeAxis(range(list, false), true, column, std::nullopt, std::nullopt);
            h << svgChart(panel + ": " + column, ax, ay, list);
        }
        h << "</div>\n";
    }
    h << "<h3>Error against texture frequency</h3>\n";
    for (const auto& sweep : sweeps) {
        std::string xColumn;
        for (const auto& [c, role] : parameterRoles(*bySweep[sweep][0]))
            if (role == "frequency") xColumn = c;
        if (xColumn.empty()) continue;
        h << "<div class='row'>\n";
        for (const std::string& band : {std::string("all"), far}) {
            std::vector<Series> list = seriesOf(bySweep[sweep], xColumn, "rmse", false, band);
            Axis ax = makeAxis(range(list, true), true, xColumn, std::nullopt, std::nullopt);
            Axis ay = makeAxis(range(list, false), true, "rmse", std::nullopt, std::nullopt);
            h << svgChart(sweep + ": rmse, " + (band == "all" ? std::string("all bands") : farName), ax, ay, list);
        }
        h << "</div>\n";
    }
}
// "shininess 64, segments 16, 512 triangles": a job's sweep point, from its first row.
std::string jobLabel(const BenchRow& r) {
    std::string label;
    for (const auto& [c, role] : parameterRoles(r)) label += (label.empty() ? "" : ", ") + c + " " + r.text(c);
    if (r.number("triangles")) label += (label.empty() ? "" : ", ") + r.text("triangles") + " triangles";
    return label.empty() ? r.text("job") : label;
}

// The anchor of a job's row of thumbnails (ids with images are [A-Za-z0-9_-]: readJobImages).
std::string jobAnchor(const std::string& id) { return "job-" + id; }

// The images behind the points: the inspector, then per sweep one row per job that has images (its
// sweep point, then each render as a thumbnail that opens in the inspector as B with the job's
// reference as A). Every job of the report's image size (the first job's) is in the inspector.
void writeImagesSection(std::ostringstream& h, const std::vector<BenchRow>& rows,
                        const std::map<std::string, store::StoredImages>& images) {
    std::vector<const BenchRow*> jobs;
    std::set<std::string> seen;
    for (const BenchRow& r : rows)
        if (images.count(r.text("job")) && seen.insert(r.text("job")).second) jobs.push_back(&r);
    if (jobs.empty()) return;
    const store::StoredImages& first = images.at(jobs[0]->text("job"));
    const int w = first.width, hh = first.height;
    ordered_json sources = ordered_json::object(), views = ordered_json::array();
    std::string initial, tables, sweep;
    size_t outside = 0; // jobs of another image size (a merge of different suites): thumbnails only
    for (const BenchRow* r : jobs) {
        const std::string id = r->text("job"), label = jobLabel(*r);
        const store::StoredImages& im = images.at(id);
        if (r->text("sweep") != sweep) {
            if (!sweep.empty()) tables += "</table></div>\n";
            sweep = r->text("sweep");
            tables += "<h3>" + report::htmlEscape(sweep) + "</h3>\n<div class='scroll'><table class='thumbs'>\n";
        }
        const bool inspectable = im.width == w && im.height == hh;
        if (!inspectable) ++outside;
        tables += "<tr id='" + jobAnchor(id) + "'><td class='l'>" + report::htmlEscape(label) + "</td>";
        const std::string folder = std::string(store::kImagesFolder) + "/" + id + "/";
        for (const store::StoredImages::Render& rd : im.renders) {
            const std::string view = id + "/" + rd.name;
            tables += "<td><figure";
            if (inspectable)
                tables += " data-inspect='" + report::htmlEscape(view) + "' data-inspect-a='" + report::htmlEscape(id + "/" + im.renders[0].name) + "'";
            tables += "><img src='" + report::htmlEscape(folder + rd.name + ".png") + "' alt='" +
                      report::htmlEscape(label + ": " + rd.name) + "' width='128' height='" + std::to_string(128 * im.height / im.width) +
                      "' loading='lazy' decoding='async'><figcaption>" + report::htmlEscape(rd.name) + "</figcaption></figure></td>";
            if (!inspectable) continue;
            sources[view] = folder + "data.js";
            ordered_json v = {{"id", view}, {"label", sweep + ", " + label + ": " + rd.name}, {"kind", "render"},
                              {"source", view}, {"png", folder + rd.name + ".png"}, {"objects", im.objects}};
            if (rd.background) v["background"] = {rd.background->x, rd.background->y, rd.background->z};
            views.push_back(v);
            if (initial.empty() && rd.name.find("gouraud") != std::string::npos) initial = view;
        }
        tables += "</tr>\n";
    }
    tables += "</table></div>\n";
    h << "<h2>Images behind the points</h2>\n<p class='note'>Every render of each job, at the bench's image size ("
      << w << "x" << hh << ", the size the metrics were taken at: the inspector shows the pixels that were compared, "
         "not a finer rendering), from <code>images/</code> beside this page. Click a point of a shading plot for its job's "
         "row, a thumbnail to open it in the inspector as B with its job's reference as A.";
    if (outside) h << " " << outside << " jobs of another image size have thumbnails only.";
    h << "</p>\n";
    h << report::inspectorPanel(
        "<p class='dim'>Values are linear, " + report::halfFloatPrecisionHtml() +
        " A colour that is the sum of the four layers (checked at every pixel when the job stored it) is summed here "
        "from them.</p>");
    h << tables;
    const ordered_json meta = {{"width", w}, {"height", hh}, {"objects", ordered_json::array()}, {"sources", sources},
                               {"views", views}, {"initial", initial.empty() ? views[0]["id"] : ordered_json(initial)}};
    h << report::inspectorScript() << "<script>SD.init(" << report::jsonForScript(meta.dump()) << ");</script>\n";
}
} // namespace

void writeBenchReport(const std::vector<BenchRow>& rows, const fs::path& dir, const std::string& title) {
    // The jobs' stored images (none for jobs stored by an older shadediff).
    std::map<std::string, store::StoredImages> images;
    for (const auto& r : rows)
        if (!images.count(r.text("job")))
            if (auto im = store::readJobImages(dir, r.text("job"))) images[r.text("job")] = std::move(*im);
    store::writeBenchReport(rows, dir, title, images);
}

void store::writeBenchReport(const std::vector<BenchRow>& rows, const fs::path& dir, const std::string& title,
                             const std::map<std::string, StoredImages>& images) {
    // The three files are put in place together: the folder holds the old report or the new one.
    core::OutputTransaction together;
    std::vector<std::string> cols = columnsOf(rows);
    // results.csv
    {
        std::ostringstream s;
        for (size_t i = 0; i < cols.size(); ++i) s << (i ? "," : "") << csvCell(cols[i]);
        s << "\n";
        for (const auto& r : rows) {
            for (size_t i = 0; i < cols.size(); ++i) {
                const BenchValue* v = r.find(cols[i]);
                s << (i ? "," : "") << (v ? csvCell(*v) : "");
            }
            s << "\n";
        }
        writeText(dir / "results.csv", s.str());
    }
    // results.json
    {
        ordered_json doc;
        doc["suite"] = title;
        doc["columns"] = cols;
        doc["rows"] = ordered_json::array();
        for (const auto& r : rows) {
            ordered_json o = ordered_json::object();
            for (const auto& c : cols) {
                const BenchValue* v = r.find(c);
                if (!v || std::holds_alternative<std::monostate>(*v)) o[c] = nullptr;
                else if (std::holds_alternative<double>(*v)) o[c] = std::get<double>(*v);
                else o[c] = std::get<std::string>(*v);
            }
            doc["rows"].push_back(o);
        }
        writeText(dir / "results.json", doc.dump(1) + "\n");
    }

    // Panels: sweep x group parameters; within each, one series per shininess.
    std::vector<std::string> panels;
    std::map<std::string, std::vector<const BenchRow*>> byPanel;
    std::set<std::string> rasters;
    for (const auto& r : rows) {
        if (!r.text("raster").empty()) rasters.insert(r.text("raster"));
        if (r.text("kind") == kTextureSweep) continue; // their own section, below
        std::string k = panelKey(r);
        if (!byPanel.count(k)) panels.push_back(k);
        byPanel[k].push_back(&r);
    }

    auto linkOf = [&](const BenchRow& r) { return images.count(r.text("job")) ? jobAnchor(r.text("job")) : std::string(); };

    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>shadediff bench: " << report::htmlEscape(title)
      << "</title>\n" << report::themeStyle()
      << "<style>.note{color:var(--dim);font-size:90%}svg{border-radius:3px}</style></head><body>\n";
    h << "<h1>shadediff bench: " << report::htmlEscape(title) << "</h1>\n";
    size_t jobs = 0;
    {
        std::set<std::string> ids;
        for (const auto& r : rows) ids.insert(r.text("job"));
        jobs = ids.size();
    }
    h << "<p>" << jobs << " jobs, " << rows.size() << " rows";
    if (!rows.empty()) h << ", images " << rows[0].text("width") << "x" << rows[0].text("height");
    // Only what the suite ran is described: a texture-only suite has no exact renders and no shading
    // sections.
    if (!rasters.empty()) h << ". Raster images: ";
    bool firstR = true;
    for (const auto& r : rasters) {
        h << (firstR ? "" : ", ")
          << (r == "gl" ? "OpenGL rasterizer" : r == "ray-twin" ? "the ray caster's twins (no GL context)" : r);
        firstR = false;
    }
    std::set<std::string> references;
    for (const BenchRow& r : rows)
        if (!r.text("reference").empty() && r.text("kind") != kTextureSweep) references.insert(r.text("reference"));
    if (!references.empty()) {
        h << ". Reference geometry of the <code>exact</code> renders:";
        bool firstRef = true;
        for (const std::string& ref : references) {
            h << (firstRef ? " " : ", ") << report::htmlEscape(ref);
            firstRef = false;
        }
        h << " (a mesh's <code>exact</code> is per-pixel Phong on its interpolated normals)";
    }
    if (!panels.empty())
        h << ". Shading errors are against the ray caster's <code>exact</code> reference (mask <code>interior</code>) "
             "unless marked <em>vs ray phong</em> (the same mesh, so only shading differs)";
    h << ". Data: <a href='results.csv'>results.csv</a>, <a href='results.json'>results.json</a>.</p>\n";
    auto finish = [&] { // the texture section, the images, then the three files go in place together
        writeTextureSection(h, rows);
        writeImagesSection(h, rows, images);
        h << "</body></html>\n";
        writeText(dir / "report.html", report::withContents(h.str()));
        together.commit();
    };
    if (panels.empty()) return finish(); // no shading sweep ran: none of its sections

    // Headline table.
    h << "<h2>Triangles needed for flip &lt; " << report::fmt("%.4g", kFlipTarget) << " and |specular_loss| &lt; "
      << report::fmt("%.4g", kSpecularLossTarget * 100) << "%</h2>\n"
      << "<p class='note'>The smallest tested triangle count from which every finer mesh of the sweep meets both "
         "targets against the exact reference; &ldquo;&gt; N&rdquo;: not met up to the finest mesh tested (N "
         "triangles).</p>\n<table><tr><th>sweep / group</th><th>shininess</th><th>Gouraud needs</th>"
         "<th>Phong needs</th><th>flat needs</th><th>ratio Gouraud / Phong</th></tr>\n";
    for (const auto& panel : panels) {
        std::map<double, std::string> seriesByF;
        std::map<std::string, std::map<std::string, std::vector<const BenchRow*>>> bySeries; // series -> mode -> rows
        for (const BenchRow* r : byPanel[panel]) {
            std::string sk = seriesKey(*r);
            seriesByF[seriesOrder(*r)] = sk;
            bySeries[sk][r->text("mode")].push_back(r);
        }
        std::vector<std::string> order;
        for (const auto& [f, sk] : seriesByF)
            if (std::find(order.begin(), order.end(), sk) == order.end()) order.push_back(sk);
        for (const auto& sk : order) {
            double maxTri = 0;
            for (const auto& [m, rs] : bySeries[sk])
                for (const BenchRow* r : rs) maxTri = std::max(maxTri, r->number("triangles").value_or(0));
            auto cell = [&](const std::string& mode) -> std::pair<std::string, std::optional<double>> {
                auto n = trianglesNeeded(bySeries[sk][mode]);
                if (n) return {report::fmt("%.0f", *n), n};
                return {"&gt; " + report::fmt("%.0f", maxTri), std::nullopt};
            };
            auto g = cell("gouraud"), p = cell("phong"), f = cell("flat");
            std::string ratio;
            if (g.second && p.second && *p.second > 0) ratio = report::fmt("%.1f", *g.second / *p.second);
            else if (!g.second && p.second && *p.second > 0) ratio = "&gt; " + report::fmt("%.1f", maxTri / *p.second);
            h << "<tr><td class='l'>" << report::htmlEscape(panel) << "</td><td>" << report::htmlEscape(sk.substr(2)) << "</td><td>"
              << g.first << "</td><td>" << p.first << "</td><td>" << f.first << "</td><td>" << ratio << "</td></tr>\n";
        }
    }
    h << "</table>\n";

    // Error against triangle count, per panel and mode.
    struct Plot {
        std::string column, label;
    };
    const std::vector<Plot> plots = {{"flip", "flip"}, {"specular_loss", "specular_loss"},
                                     {"mesh_flip", "flip vs ray phong"}};
    h << "<h2>Error against triangle count</h2>\n<p class='note'>Log axes; one line per shininess. Values at or "
         "below "
      << report::fmt("%.4g", kLogFloor) << " (an exact match) sit on the floor of the axis; a hollow marker is a negative "
                           "specular_loss (the test brighter than the reference over the highlight, as Gouraud is "
                           "when a vertex inside a narrow highlight spreads it over its whole fan), drawn at its "
                           "magnitude.</p>\n";
    for (const auto& panel : panels) {
        h << "<h3>" << report::htmlEscape(panel) << "</h3>\n";
        for (const auto& plot : plots) {
            // One y range per metric across the three modes so they compare at a glance.
            std::vector<double> xs, ys;
            for (const BenchRow* r : byPanel[panel]) {
                if (auto v = r->number(plot.column)) ys.push_back(*v);
                if (auto t = r->number("triangles")) xs.push_back(*t);
            }
            if (ys.empty()) continue;
            Axis ax = makeAxis(xs, true, "triangles", std::nullopt, std::nullopt);
            Axis ay = makeAxis(ys, true, plot.label, std::nullopt, std::nullopt);
            h << "<div class='row'>\n";
            for (const char* mode : {"flat", "gouraud", "phong"}) {
                std::map<double, Series> series;
                for (const BenchRow* r : byPanel[panel]) {
                    if (r->text("mode") != mode) continue;
                    auto x = r->number("triangles");
                    auto y = r->number(plot.column);
                    if (!x || !y) continue;
                    Series& s = series[seriesOrder(*r)];
                    s.label = seriesKey(*r);
                    s.points.emplace_back(*x, *y);
                    s.links.push_back(linkOf(*r));
                }
                std::vector<Series> list;
                int c = 0;
                for (auto& [f, s] : series) {
                    s.color = kPalette[c++ % 10];
                    list.push_back(s);
                }
                h << svgChart(std::string(mode) + ": " + plot.label, ax, ay, list);
            }
            h << "</div>\n";
        }
    }

    // Gouraud's peak loss against the model.
    h << "<h2>Gouraud's peak highlight loss against the worst-case prediction</h2>\n"
         "<p class='note'>Dots: measured peak loss 1 - test peak / reference peak of the brightest highlight. "
         "Solid: the prediction 1 - cos<sup>f</sup>(m&delta;/2), &delta; the angle between neighbouring vertex "
         "normals (UV sphere: max(360&deg;/segments, 180&deg;/rings)), m = 2 for Phong's R&middot;V, 1 for "
         "Blinn-Phong's N&middot;H. Dashed: the interpolation bound 1 - cos<sup>f</sup>(m&kappa;&rho;), &rho; half "
         "the diagonal of a grid cell (the highlight centred in a cell), &kappa; the curvature factor of a near eye "
         "and light (docs/bench.md); 1 where the nearest vertex may fall outside the highlight. Every dot should "
         "lie on or under its dashed line.</p>\n<div class='row'>\n";
    bool anyPeak = false;
    for (const auto& panel : panels) {
        std::map<double, Series> measured, predicted, bound;
        std::vector<double> xs, ys;
        for (const BenchRow* r : byPanel[panel]) {
            if (r->text("mode") != "gouraud") continue;
            auto d = r->number("delta_deg");
            auto loss = r->number("peak_loss");
            auto pred = r->number("predicted_peak_loss");
            auto b = r->number("bound_peak_loss");
            if (!d || !loss || !pred) continue;
            double f = seriesOrder(*r);
            Series& m = measured[f];
            m.label = seriesKey(*r);
            m.line = false;
            m.points.emplace_back(*d, *loss);
            m.links.push_back(linkOf(*r));
            Series& p = predicted[f];
            p.label = "prediction";
            p.markers = false;
            p.points.emplace_back(*d, *pred);
            if (b) {
                Series& bs = bound[f];
                bs.label = "bound";
                bs.markers = false;
                bs.dashed = true;
                bs.points.emplace_back(*d, *b);
            }
            xs.push_back(*d);
            ys.push_back(*loss);
        }
        if (measured.empty()) continue;
        anyPeak = true;
        // Smooth prediction curves over the tested range.
        for (auto& [f, p] : predicted) {
            auto [lo, hi] = std::minmax_element(xs.begin(), xs.end());
            const BenchRow* any = nullptr;
            for (const BenchRow* r : byPanel[panel])
                if (r->text("mode") == "gouraud" && seriesOrder(*r) == f) any = r;
            int m = any && any->text("specular_model") == "blinn-phong" ? 1 : 2;
            p.points.clear();
            for (int i = 0; i <= 60; ++i) {
                double d = std::pow(10.0, std::log10(*lo) + (std::log10(*hi) - std::log10(*lo)) * i / 60.0);
                p.points.emplace_back(d, predictedPeakLoss(f, d * kPi / 180, m));
            }
        }
        std::vector<Series> list;
        int c = 0;
        for (auto& [f, m] : measured) {
            std::string color = kPalette[c++ % 10];
            m.color = color;
            list.push_back(m);
            predicted[f].color = color;
            predicted[f].label = m.label + " pred.";
            list.push_back(predicted[f]);
            if (bound.count(f)) {
                bound[f].color = color;
                bound[f].label = m.label + " bound";
                list.push_back(bound[f]);
            }
        }
        Axis ax = makeAxis(xs, true, "delta (degrees)", std::nullopt, std::nullopt);
        Axis ay = makeAxis({0.0, 1.0}, false, "peak loss", -0.05, 1.05);
        h << svgChart(panel, ax, ay, list);
    }
    h << "</div>\n";
    if (!anyPeak) h << "<p>No sweep of a sphere with explicit segments and rings: nothing to predict.</p>\n";
    finish();
}

} // namespace pipeline
