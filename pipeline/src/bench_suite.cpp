// Bench suites: reading the sweep description, expanding it into jobs, sharding the job list.
#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_text.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "pipeline/bench.h"

namespace pipeline {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Bumped whenever a job's rows change meaning, so stored results of an older build are not reused.
constexpr const char* kBenchFormat = "shadediff-bench-2"; // 2: kappa with 1 / cos(gamma)
// A texture job hashes its kind too (the same scene text is a different job as a texture sweep),
// and the scene without the keys it sets itself.

void checkKeys(const json& obj, const std::vector<std::string>& allowed, const std::string& file,
               const std::string& where) {
    if (!obj.is_object()) core::fail(file + ": " + where + ": expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
        std::string near = core::nearestKey(it.key(), allowed);
        core::fail(file + ": " + where + ": unknown key '" + it.key() + "'" +
                   (near.empty() ? "" : "; did you mean '" + near + "'?"));
    }
}

std::string requireString(const json& obj, const char* key, const std::string& file, const std::string& where) {
    if (!obj.contains(key)) core::fail(file + ": " + where + ": missing key '" + key + "'");
    if (!obj[key].is_string()) core::fail(file + ": " + where + "/" + key + ": expected a string");
    return obj[key].get<std::string>();
}

bool validName(const std::string& s) {
    if (s.empty() || s.size() > 64) return false;
    return std::all_of(s.begin(), s.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
    });
}

std::string sanitizeName(const std::string& s) {
    std::string out;
    for (char c : s) {
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
        bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
        out += ok ? c : '-';
    }
    if (out.empty()) out = "scene";
    return out.substr(0, 64);
}

// The cell written for a value when the suite gives no label.
std::string defaultLabel(const json& v, const std::string& file, const std::string& where) {
    if (v.is_string()) return v.get<std::string>();
    if (v.is_number() || v.is_boolean()) return v.dump();
    if (v.is_array() && !v.empty() && std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number(); })) {
        bool same = std::all_of(v.begin(), v.end(), [&](const json& e) { return e == v[0]; });
        if (same) return v[0].dump();
        std::string s;
        for (size_t i = 0; i < v.size(); ++i) s += (i ? "x" : "") + v[i].dump();
        return s;
    }
    if (v.is_object() && v.contains("type") && v["type"].is_string()) return v["type"].get<std::string>();
    core::fail(file + ": " + where + ": give \"labels\" for values that are not numbers or strings");
}

// A JSON-pointer reference token: '~' -> "~0", '/' -> "~1" (RFC 6901).
std::string escapeToken(const std::string& key) {
    std::string out;
    for (char c : key) out += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    return out;
}

std::string defaultRole(const std::string& path) {
    std::string last = path.substr(path.rfind('/') + 1);
    if (last == "segments" || last == "rings" || last == "subdivisions") return "tessellation";
    if (last == "shininess") return "shininess";
    return "group";
}

BenchParameter readParameter(const json& p, const std::string& file, const std::string& where, bool quick) {
    checkKeys(p, {"name", "role", "path", "paths", "values", "labels", "quick"}, file, where);
    BenchParameter out;
    out.name = requireString(p, "name", file, where);
    if (!validName(out.name)) core::fail(file + ": " + where + "/name: '" + out.name + "' must be 1-64 of [a-z0-9_-]");
    if (p.contains("path") == p.contains("paths"))
        core::fail(file + ": " + where + ": give exactly one of \"path\" and \"paths\"");
    if (p.contains("path")) {
        out.paths.push_back(requireString(p, "path", file, where));
    } else {
        const json& ps = p["paths"];
        if (!ps.is_array() || ps.empty()) core::fail(file + ": " + where + "/paths: expected a non-empty array of strings");
        for (const json& s : ps) {
            if (!s.is_string()) core::fail(file + ": " + where + "/paths: expected strings");
            out.paths.push_back(s.get<std::string>());
        }
    }
    for (const std::string& path : out.paths) {
        if (path.empty() || path[0] != '/')
            core::fail(file + ": " + where + ": path '" + path + "' is not a JSON pointer (it starts with '/')");
        try {
            (void)json::json_pointer(path);
        } catch (const json::exception&) {
            core::fail(file + ": " + where + ": path '" + path + "' is not a valid JSON pointer");
        }
    }
    out.role = p.contains("role") ? requireString(p, "role", file, where) : defaultRole(out.paths[0]);
    if (out.role != "tessellation" && out.role != "shininess" && out.role != "group" && out.role != "frequency")
        core::fail(file + ": " + where + "/role: '" + out.role +
                   "' is not one of tessellation, shininess, group, frequency");
    if (!p.contains("values") || !p["values"].is_array() || p["values"].empty())
        core::fail(file + ": " + where + "/values: expected a non-empty array");
    const json& values = p["values"];
    std::vector<std::string> labels;
    if (p.contains("labels")) {
        const json& ls = p["labels"];
        if (!ls.is_array() || ls.size() != values.size())
            core::fail(file + ": " + where + "/labels: expected one string per value (" + std::to_string(values.size()) + ")");
        for (const json& l : ls) {
            if (!l.is_string()) core::fail(file + ": " + where + "/labels: expected strings");
            labels.push_back(l.get<std::string>());
        }
    } else {
        for (size_t i = 0; i < values.size(); ++i)
            labels.push_back(defaultLabel(values[i], file, where + "/values/" + std::to_string(i)));
    }
    for (size_t i = 0; i < values.size(); ++i) {
        if (out.paths.size() > 1 && values[i].is_array() && values[i].size() != out.paths.size())
            core::fail(file + ": " + where + "/values/" + std::to_string(i) + ": expected " +
                       std::to_string(out.paths.size()) + " values, one per path");
    }
    // Parameter columns sit beside the fixed ones; they must not take their names.
    static const std::set<std::string> kReserved = {
        "sweep", "job", "job_index", "parameters", "mode", "raster", "specular_model", "width", "height",
        "triangles", "subject", "f", "delta_deg", "curvature", "predicted_peak_loss", "bound_peak_loss",
        // a texture job's (docs/bench.md "Texture suite")
        "kind", "filter", "band", "texture", "texture_size", "reference", "pixels", "distance", "distance_min",
        "distance_max", "texels_per_pixel", "rmse", "contrast", "note"};
    if (kReserved.count(out.name) || out.name.rfind("mesh_", 0) == 0)
        core::fail(file + ": " + where + "/name: '" + out.name + "' is a results column; pick another name");
    std::set<std::string> seen;
    for (const auto& l : labels)
        if (!seen.insert(l).second) core::fail(file + ": " + where + ": two values share the label '" + l + "'");

    std::vector<size_t> chosen;
    if (quick && p.contains("quick")) {
        const json& q = p["quick"];
        if (!q.is_array() || q.empty()) core::fail(file + ": " + where + "/quick: expected a non-empty array of values");
        for (size_t i = 0; i < q.size(); ++i) {
            // A quick entry is a label or a value of the parameter.
            size_t found = values.size();
            for (size_t k = 0; k < values.size() && found == values.size(); ++k)
                if ((q[i].is_string() && q[i].get<std::string>() == labels[k]) || q[i] == values[k]) found = k;
            if (found == values.size())
                core::fail(file + ": " + where + "/quick/" + std::to_string(i) + ": " + q[i].dump() +
                           " is neither a label nor one of \"values\"");
            chosen.push_back(found);
        }
    } else {
        if (p.contains("quick") && !p["quick"].is_array())
            core::fail(file + ": " + where + "/quick: expected a non-empty array of values");
        for (size_t i = 0; i < values.size(); ++i) chosen.push_back(i);
    }
    for (size_t i : chosen) {
        out.values.push_back(values[i].dump());
        out.labels.push_back(labels[i]);
    }
    return out;
}

// The default sweep of a plain scene: the tessellation of its spheres (or else its planes) and the
// shininess of its materials with a specular colour (docs/bench.md).
BenchSweep defaultSweep(const fs::path& file, const json& scene, bool quick) {
    BenchSweep sweep;
    sweep.name = sanitizeName(file.stem().string());
    sweep.scene = file;
    sweep.sceneJson = scene.dump();
    std::vector<std::string> spheres, planes;
    if (scene.contains("objects") && scene["objects"].is_array()) {
        for (size_t i = 0; i < scene["objects"].size(); ++i) {
            const json& o = scene["objects"][i];
            if (!o.is_object() || !o.contains("shape") || !o["shape"].is_string()) continue;
            std::string at = "/objects/" + std::to_string(i);
            if (o["shape"] == "sphere") spheres.push_back(at);
            if (o["shape"] == "plane") planes.push_back(at);
        }
    }
    if (!spheres.empty()) {
        BenchParameter t{"segments", "tessellation", {}, {}, {}};
        for (const auto& s : spheres) {
            t.paths.push_back(s + "/segments");
            t.paths.push_back(s + "/rings");
        }
        std::vector<int> steps = quick ? std::vector<int>{8, 16, 32, 64} : std::vector<int>{8, 16, 32, 64, 128, 256};
        for (int n : steps) {
            json v = json::array();
            for (size_t i = 0; i < spheres.size(); ++i) {
                v.push_back(n);
                v.push_back(n / 2);
            }
            t.values.push_back(v.dump());
            t.labels.push_back(std::to_string(n));
        }
        sweep.parameters.push_back(t);
    } else if (!planes.empty()) {
        BenchParameter t{"subdivisions", "tessellation", {}, {}, {}};
        for (const auto& s : planes) t.paths.push_back(s + "/subdivisions");
        std::vector<int> steps = quick ? std::vector<int>{1, 4, 16} : std::vector<int>{1, 2, 4, 8, 16, 32, 64, 128};
        for (int n : steps) {
            t.values.push_back(json::array({n, n}).dump());
            t.labels.push_back(std::to_string(n));
        }
        sweep.parameters.push_back(t);
    }
    BenchParameter f{"shininess", "shininess", {}, {}, {}};
    if (scene.contains("materials") && scene["materials"].is_object()) {
        for (auto it = scene["materials"].begin(); it != scene["materials"].end(); ++it)
            if (it->is_object() && it->contains("specular"))
                f.paths.push_back("/materials/" + escapeToken(it.key()) + "/shininess");
    }
    if (!f.paths.empty()) {
        std::vector<int> steps = quick ? std::vector<int>{8, 64, 512} : std::vector<int>{1, 4, 16, 64, 256, 1024};
        for (int n : steps) {
            f.values.push_back(std::to_string(n));
            f.labels.push_back(std::to_string(n));
        }
        sweep.parameters.push_back(f);
    }
    return sweep;
}

// The texture keys a texture job sets itself (docs/bench.md "Texture suite").
const std::vector<std::string> kTextureJobKeys = {"min_filter", "mag_filter", "max_anisotropy"};

// A texture sweep's parameter must be able to change what a texture job measures: not one of the
// keys the job overrides, not a role that only shading jobs read.
void checkTextureParameter(const BenchParameter& par, const std::string& file, const std::string& sweep,
                           const std::string& where) {
    const std::string head = file + ": " + where + ": sweep '" + sweep + "', parameter '" + par.name + "': ";
    if (par.role != "frequency" && par.role != "group")
        core::fail(head + "role '" + par.role + "' means nothing in a texture sweep (frequency or group)");
    for (const std::string& path : par.paths) {
        const std::string last = path.substr(path.rfind('/') + 1);
        if (std::find(kTextureJobKeys.begin(), kTextureJobKeys.end(), last) != kTextureJobKeys.end())
            core::fail(head + "path '" + path + "' sets " + last +
                       ", which a texture job sets itself (min_filter, mag_filter, max_anisotropy): it would change nothing");
    }
}

// A texture job's scene as the job sees it: the keys it overrides taken out of every texture, so
// two sweep points that differ only there are the same job.
std::string textureJobScene(const json& doc) {
    if (!doc.contains("materials") || !doc["materials"].is_object()) return doc.dump();
    json d = doc;
    for (auto& m : d["materials"])
        if (m.is_object() && m.contains("texture") && m["texture"].is_object())
            for (const std::string& k : kTextureJobKeys) m["texture"].erase(k);
    return d.dump();
}

// A checker with more squares than texels along a side is not that checker (a square narrower than
// a texel: texel centres sample the pattern, a flat or aliased texture): a texture sweep refuses it.
void checkCheckerSampling(const json& doc, const std::string& where) {
    if (!doc.contains("materials") || !doc["materials"].is_object()) return;
    for (auto it = doc["materials"].begin(); it != doc["materials"].end(); ++it) {
        const json& m = it.value();
        if (!m.is_object() || !m.contains("texture") || !m["texture"].is_object() || !m["texture"].contains("checker"))
            continue;
        const json& c = m["texture"]["checker"];
        const json squares = c.value("squares", json::array({8, 8})), res = c.value("resolution", json::array({256, 256}));
        for (int k = 0; k < 2; ++k)
            if (squares[k].get<long long>() > res[k].get<long long>())
                core::fail(where + ": /materials/" + escapeToken(it.key()) + "/texture/checker: " + squares[0].dump() +
                           " x " + squares[1].dump() + " squares on " + res[0].dump() + " x " + res[1].dump() +
                           " texels: a square narrower than a texel, so the texture is not that checker (the aliasing "
                           "limit of a texture sweep: squares <= resolution)");
    }
}

uint64_t fnv1a(const std::string& s) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

// Writes `value` at `path` of `doc`. The parent must exist; an object member may be added (a key
// the scene leaves at its default), an array element only replaced.
void setAt(json& doc, const std::string& path, const json& value, const std::string& where) {
    json::json_pointer ptr(path);
    json::json_pointer parent = ptr.parent_pointer();
    if (!doc.contains(parent)) core::fail(where + ": path '" + path + "' names nothing in the base scene");
    json& p = doc[parent];
    const std::string& last = ptr.back();
    if (p.is_array()) {
        char* end = nullptr;
        unsigned long i = std::strtoul(last.c_str(), &end, 10);
        if (last.empty() || *end != '\0' || i >= p.size())
            core::fail(where + ": path '" + path + "' names no element of the array " + parent.to_string());
        p[i] = value;
    } else if (p.is_object()) {
        p[last] = value;
    } else {
        core::fail(where + ": path '" + path + "': " + parent.to_string() + " is neither an object nor an array");
    }
}

} // namespace

BenchSuite loadBenchSuite(const fs::path& file, bool quick) {
    std::string name = file.string();
    json doc = core::parseJsonText(core::readInputFile(file, "bench suite"), name);
    BenchSuite suite;
    suite.file = file;
    if (!doc.is_object()) core::fail(name + ": expected a JSON object (a bench suite or a scene)");
    if (!doc.contains("sweeps")) {
        suite.name = sanitizeName(file.stem().string());
        if (doc.contains("image") && doc["image"].is_object()) {
            const json& im = doc["image"];
            if (im.contains("width") && im["width"].is_number_integer()) suite.width = im["width"].get<int>();
            if (im.contains("height") && im["height"].is_number_integer()) suite.height = im["height"].get<int>();
        }
        suite.sweeps.push_back(defaultSweep(file, doc, quick));
    } else {
        checkKeys(doc, {"name", "description", "image", "sweeps"}, name, "/");
        suite.name = doc.contains("name") ? requireString(doc, "name", name, "") : sanitizeName(file.stem().string());
        if (doc.contains("description") && !doc["description"].is_string())
            core::fail(name + ": /description: expected a string");
        if (doc.contains("image")) {
            const json& im = doc["image"];
            checkKeys(im, {"width", "height"}, name, "/image");
            for (const char* k : {"width", "height"}) {
                if (!im.contains(k)) continue;
                if (!im[k].is_number_integer() || im[k].get<long long>() < 1 || im[k].get<long long>() > core::kMaxImageSize)
                    core::fail(name + ": /image/" + k + ": expected an integer in [1, " + std::to_string(core::kMaxImageSize) + "]");
            }
            if (im.contains("width")) suite.width = im["width"].get<int>();
            if (im.contains("height")) suite.height = im["height"].get<int>();
        }
        const json& sweeps = doc["sweeps"];
        if (!sweeps.is_array() || sweeps.empty()) core::fail(name + ": /sweeps: expected a non-empty array");
        for (size_t i = 0; i < sweeps.size(); ++i) {
            std::string where = "/sweeps/" + std::to_string(i);
            const json& s = sweeps[i];
            checkKeys(s, {"name", "description", "kind", "scene", "parameters"}, name, where);
            BenchSweep sweep;
            sweep.name = requireString(s, "name", name, where);
            if (s.contains("kind")) {
                sweep.kind = requireString(s, "kind", name, where);
                if (sweep.kind != kShadingSweep && sweep.kind != kTextureSweep)
                    core::fail(name + ": " + where + "/kind: '" + sweep.kind + "' is not one of shading, texture");
            }
            if (!validName(sweep.name)) core::fail(name + ": " + where + "/name: '" + sweep.name + "' must be 1-64 of [a-z0-9_-]");
            fs::path scene = requireString(s, "scene", name, where);
            sweep.scene = scene.is_absolute() ? scene : file.parent_path() / scene;
            std::error_code ec;
            if (!fs::exists(sweep.scene, ec))
                core::fail(name + ": " + where + "/scene: cannot read '" + sweep.scene.string() + "': not found");
            json base = core::parseJsonText(core::readInputFile(sweep.scene, "scene file"), sweep.scene.string());
            if (!base.is_object()) core::fail(sweep.scene.string() + ": expected a JSON object (a scene)");
            sweep.sceneJson = base.dump();
            if (s.contains("parameters")) {
                const json& ps = s["parameters"];
                if (!ps.is_array()) core::fail(name + ": " + where + "/parameters: expected an array");
                std::set<std::string> names;
                for (size_t j = 0; j < ps.size(); ++j) {
                    std::string pw = where + "/parameters/" + std::to_string(j);
                    sweep.parameters.push_back(readParameter(ps[j], name, pw, quick));
                    if (!names.insert(sweep.parameters.back().name).second)
                        core::fail(name + ": " + pw + "/name: '" + sweep.parameters.back().name + "' is used twice");
                    if (sweep.kind == kTextureSweep) checkTextureParameter(sweep.parameters.back(), name, sweep.name, pw);
                }
            }
            suite.sweeps.push_back(std::move(sweep));
        }
    }
    if (quick) {
        suite.width = std::min(suite.width, 128);
        suite.height = std::min(suite.height, 96);
    }
    std::set<std::string> names;
    for (const auto& s : suite.sweeps)
        if (!names.insert(s.name).second) core::fail(name + ": two sweeps are named '" + s.name + "'");
    return suite;
}

BenchSuite loadBenchSuites(const std::vector<fs::path>& files, bool quick) {
    if (files.empty()) core::fail("bench: no suite or scene file given");
    BenchSuite all = loadBenchSuite(files[0], quick);
    for (size_t i = 1; i < files.size(); ++i) {
        BenchSuite more = loadBenchSuite(files[i], quick);
        if (more.width != all.width || more.height != all.height)
            core::fail(files[i].string() + ": image size " + std::to_string(more.width) + "x" +
                       std::to_string(more.height) + " differs from " + files[0].string() + "'s " +
                       std::to_string(all.width) + "x" + std::to_string(all.height) + "; run them separately");
        for (auto& s : more.sweeps) {
            for (const auto& t : all.sweeps)
                if (t.name == s.name)
                    core::fail(files[i].string() + ": sweep '" + s.name + "' is also in an earlier file");
            all.sweeps.push_back(std::move(s));
        }
        all.name += "+" + more.name;
    }
    return all;
}

fs::path defaultSuiteFile() {
    const char* leaf = "accuracy.json";
    std::vector<fs::path> tried;
    if (const char* dir = std::getenv("SHADEDIFF_BENCH_DIR")) tried.push_back(fs::path(dir) / leaf);
    tried.push_back(fs::path("bench") / leaf);
    // The executable lives in <build>/cli/shadediff; a build folder inside the source tree finds
    // <source>/bench, an installed one <prefix>/share/shadediff/bench.
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        fs::path d = exe.parent_path();
        for (int up = 0; up < 3 && !d.empty(); ++up, d = d.parent_path()) {
            tried.push_back(d / "bench" / leaf);
            tried.push_back(d / "share" / "shadediff" / "bench" / leaf);
        }
    }
    for (const auto& p : tried)
        if (fs::is_regular_file(p)) return p;
    std::string list;
    for (const auto& p : tried) list += (list.empty() ? "" : ", ") + p.string();
    core::fail(std::string("bench: no suite given and ") + leaf + " not found (looked in " + list +
               "); pass SUITE.json or set SHADEDIFF_BENCH_DIR");
}

std::vector<BenchJob> expandJobs(const BenchSuite& suite) {
    // Counted before any job is made: a few lines of values multiply to millions of jobs.
    size_t total = 0;
    for (const BenchSweep& sweep : suite.sweeps) {
        size_t count = 1;
        std::string product;
        for (const BenchParameter& par : sweep.parameters) {
            count = std::min(count * par.values.size(), kMaxBenchJobs + 1); // values <= kMaxBenchJobs each
            product += (product.empty() ? "" : " x ") + std::to_string(par.values.size()) + " " + par.name;
        }
        total = std::min(total + count, kMaxBenchJobs + 1);
        if (total > kMaxBenchJobs)
            core::fail(suite.file.string() + ": sweep '" + sweep.name + "' (" + (product.empty() ? "1" : product) +
                       ") takes the suite over the limit of " + std::to_string(kMaxBenchJobs) +
                       " jobs; split it into several suites");
    }
    std::vector<BenchJob> jobs;
    auto files = std::make_shared<core::SceneFileCache>();
    for (const BenchSweep& sweep : suite.sweeps) {
        json base = json::parse(sweep.sceneJson);
        std::vector<size_t> counter(sweep.parameters.size(), 0);
        while (true) {
            json doc = base;
            BenchJob job;
            job.sweep = sweep.name;
            job.kind = sweep.kind;
            job.sceneFile = sweep.scene;
            job.width = suite.width;
            job.height = suite.height;
            std::string where = "sweep '" + sweep.name + "'";
            for (size_t p = 0; p < sweep.parameters.size(); ++p) {
                const BenchParameter& par = sweep.parameters[p];
                json v = json::parse(par.values[counter[p]]);
                std::string pw = where + " (" + par.name + " = " + par.labels[counter[p]] + ")";
                for (size_t k = 0; k < par.paths.size(); ++k) {
                    bool perPath = par.paths.size() > 1 && v.is_array() && v.size() == par.paths.size();
                    setAt(doc, par.paths[k], perPath ? v[k] : v, sweep.scene.string() + ": " + pw);
                }
                job.parameters.emplace_back(par.name, par.labels[counter[p]]);
                job.roles.push_back(par.role);
            }
            job.sceneText = doc.dump();
            std::string display = sweep.scene.string() + " [" + where;
            for (const auto& [n, l] : job.parameters) display += ", " + n + "=" + l;
            display += "]";
            // The strict loader is the judge of every edited scene, before any job runs.
            core::Scene scene = core::loadSceneFromText(job.sceneText, display, sweep.scene.parent_path(), files.get());
            core::setImageSize(scene, suite.width, suite.height);
            if (job.kind == kTextureSweep) {
                if (std::none_of(scene.materials.begin(), scene.materials.end(), [](const core::Material& m) { return m.texture >= 0; }))
                    core::fail(display + ": a texture sweep's scene has no textured material");
                checkCheckerSampling(doc, suite.file.string() + ": " + display);
            }
            char hash[17];
            // texture-2: rows carry a note (docs/bench.md "Texture suite").
            std::string kindLine = job.kind == kTextureSweep ? std::string("texture-2\n") : std::string();
            std::snprintf(hash, sizeof hash, "%016" PRIx64,
                          fnv1a(std::string(kBenchFormat) + "\n" + kindLine + std::to_string(suite.width) + "x" +
                                std::to_string(suite.height) + "\n" +
                                (job.kind == kTextureSweep ? textureJobScene(doc) : job.sceneText)));
            job.index = jobs.size();
            job.files = files;
            job.id = sweep.name + "-" + std::string(hash).substr(0, 12);
            jobs.push_back(std::move(job));
            // Odometer over the parameters, the last one fastest.
            bool carry = true;
            for (size_t p = sweep.parameters.size(); carry && p > 0;) {
                --p;
                if (++counter[p] < sweep.parameters[p].values.size()) carry = false;
                else counter[p] = 0;
            }
            if (carry) break;
        }
    }
    // Two sweep points that are one job: name the parameter(s) in which they differ.
    std::map<std::string, const BenchJob*> ids;
    for (const auto& j : jobs) {
        auto [it, fresh] = ids.emplace(j.id, &j);
        if (fresh) continue;
        std::string which, points;
        for (size_t p = 0; p < j.parameters.size(); ++p) {
            const auto& [n, l] = it->second->parameters[p];
            if (l == j.parameters[p].second) continue;
            which += (which.empty() ? "'" : ", '") + n + "'";
            points += (points.empty() ? "" : ", ") + n + "=" + l + " and " + j.parameters[p].second;
        }
        core::fail(suite.file.string() + ": sweep '" + j.sweep + "': parameter " + which + " changes nothing a " +
                   j.kind + " job renders (" + points + " are the same job " + j.id + ")");
    }
    return jobs;
}

Shard parseShard(const std::string& text) {
    Shard s;
    int consumed = 0;
    long long k = 0, n = 0;
    if (std::sscanf(text.c_str(), "%lld/%lld%n", &k, &n, &consumed) != 2 || consumed != int(text.size()) ||
        text.find_first_of(" +-") != std::string::npos || n < 1 || k < 1 || k > n || n > 1000000)
        core::fail("--shard '" + text + "': expected K/N with 1 <= K <= N (e.g. 3/8)");
    s.k = int(k);
    s.n = int(n);
    return s;
}

std::vector<BenchJob> shardJobs(const std::vector<BenchJob>& jobs, Shard shard) {
    std::vector<BenchJob> out;
    for (const auto& j : jobs)
        if (int(j.index % size_t(shard.n)) == shard.k - 1) out.push_back(j);
    return out;
}

} // namespace pipeline
