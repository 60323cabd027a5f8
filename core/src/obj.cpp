// OBJ + MTL through tinyobjloader. tinyobjloader skips what it cannot use (faces with bad indices,
// unknown materials, missing MTL files) with a warning at best, and reads out of bounds on some
// bad indices; so a pre-scan of the text checks everything the spec calls an error, with line
// numbers, before tinyobjloader sees the file, and its output is checked again before use.
#include "core/obj.h"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <sys/stat.h>
#include <map>
#include <set>
#include <string_view>
#include <unordered_map>

#include <tiny_obj_loader.h>

#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "core/texture.h"

namespace core {

namespace fs = std::filesystem;

namespace {

// The names of an `mtllib` line as tinyobjloader splits them: the text after "mtllib" and one
// blank, split at spaces, a backslash escaping the next character ("my\\ file.mtl"). Used for
// messages only: which MTL file is read is decided by MtlReader, which tinyobjloader calls.
std::vector<std::string> mtllibNames(std::string_view line) {
    size_t p = line.find("mtllib");
    std::string rest(p == std::string_view::npos || p + 7 > line.size() ? std::string_view() : line.substr(p + 7));
    std::vector<std::string> names;
    std::string token;
    bool escaping = false;
    for (char ch : rest) {
        if (!escaping && ch == '\\') {
            escaping = true;
            continue;
        }
        if (!escaping && ch == ' ') {
            if (!token.empty()) names.push_back(token);
            token.clear();
            continue;
        }
        escaping = false;
        token += ch;
    }
    if (!token.empty()) names.push_back(token);
    return names;
}

// Calls visit(line number, line) for every line of text, split at \n, \r\n or \r (tinyobjloader
// accepts all three); a last line without a terminator counts, an empty one after the last
// terminator does not. The lines are views into text: nothing is copied.
template <class Visit>
void forEachLine(std::string_view text, Visit&& visit) {
    size_t line = 0, start = 0;
    for (size_t i = 0; i <= text.size(); ++i) {
        if (i < text.size() && text[i] != '\n' && text[i] != '\r') continue;
        if (i == text.size() && start == i) break;
        visit(++line, text.substr(start, i - start));
        if (i + 1 < text.size() && text[i] == '\r' && text[i + 1] == '\n') ++i;
        start = i + 1;
    }
}

// The words of a line up to a '#' comment, split at spaces and tabs, as views into the line.
void tokens(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    size_t start = 0;
    for (size_t i = 0; i <= line.size(); ++i) {
        bool end = i == line.size() || line[i] == '#';
        if (end || line[i] == ' ' || line[i] == '\t') {
            if (i > start) out.push_back(line.substr(start, i - start));
            start = i + 1;
        }
        if (end) break;
    }
}

// OBJ and MTL are both made of statements, a keyword and its words on one line: calls
// visit(line number, line, its words, the keyword = words[0]) for every line with a word.
using Words = std::vector<std::string_view>;
template <class Visit>
void forEachStatement(std::string_view text, Visit&& visit) {
    Words t;
    forEachLine(text, [&](size_t line, std::string_view l) {
        tokens(l, t);
        if (!t.empty()) visit(line, l, t, std::string(t[0]));
    });
}

std::string trimRight(std::string s) {
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.pop_back();
    return s;
}

// The text after the keyword, as tinyobjloader takes a material name for newmtl (whole rest).
std::string restOfLine(std::string_view line, std::string_view keyword) {
    size_t p = line.find(keyword);
    if (p == std::string_view::npos) return "";
    p += keyword.size();
    while (p < line.size() && (line[p] == ' ' || line[p] == '\t')) ++p;
    return trimRight(std::string(line.substr(p)));
}

struct Where {
    std::string file;
    [[noreturn]] void error(size_t line, const std::string& what) const {
        fail(file + ":" + std::to_string(line) + ": " + what);
    }
};

// A finite decimal number that also fits a float (tinyobjloader stores floats). strtod also reads
// hexadecimal ("0x10", "0x1p3"), which tinyobjloader reads as 0: refused as not a number.
double parseNumber(const Where& w, size_t line, std::string_view word, const char* keyword) {
    const std::string tok(word); // strtod needs the terminating NUL
    const char* s = tok.c_str();
    char* end = nullptr;
    errno = 0;
    double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || tok.find_first_of("xX") != std::string::npos)
        w.error(line, std::string(keyword) + ": '" + tok + "' is not a number");
    if (!std::isfinite(v)) w.error(line, std::string(keyword) + ": '" + tok + "' is not a finite number");
    if (std::fabs(v) > double(FLT_MAX))
        w.error(line, std::string(keyword) + ": '" + tok + "' does not fit a float (|v| <= 3.4e38)");
    return v;
}

struct Usemtl {
    size_t line;
    std::string name;
    bool used = false; // some face follows it
};

struct Prescan {
    size_t vertices = 0, texcoords = 0, normals = 0, faces = 0;
    size_t triangles = 0; // after triangulation: sum of (n - 2)
    std::vector<Usemtl> usemtls;
    std::vector<std::pair<size_t, std::vector<std::string>>> mtllibs; // line, file names
};

// One face corner "v", "v/t", "v//n" or "v/t/n"; checks each index against the counts so far.
void checkCorner(const Where& w, size_t line, std::string_view word, const Prescan& p) {
    const std::string tok(word);
    const char* names[3] = {"vertex", "texture coordinate", "normal"};
    const size_t counts[3] = {p.vertices, p.texcoords, p.normals};
    size_t part = 0, start = 0;
    for (size_t i = 0; i <= tok.size(); ++i) {
        if (i < tok.size() && tok[i] != '/') continue;
        if (part > 2) w.error(line, "f: '" + tok + "' has more than three indices (v/vt/vn)");
        std::string s = tok.substr(start, i - start);
        if (s.empty()) {
            if (part == 0) w.error(line, "f: '" + tok + "' has no vertex index");
        } else {
            char* end = nullptr;
            errno = 0;
            long long v = std::strtoll(s.c_str(), &end, 10);
            if (*end != '\0' || end == s.c_str()) w.error(line, "f: '" + tok + "' is not an index");
            if (v == 0) w.error(line, std::string("f: ") + names[part] + " index 0 (OBJ indices start at 1)");
            long long n = (long long)counts[part];
            if (errno == ERANGE || v > n || v < -n || v > INT_MAX || v < INT_MIN)
                w.error(line, std::string("f: ") + names[part] + " index " + s + " out of range (" +
                                  std::to_string(n) + " defined so far)");
        }
        ++part;
        start = i + 1;
    }
}

Prescan prescanObj(std::string_view text, const Where& w) {
    Prescan p;
    Usemtl* current = nullptr;
    forEachStatement(text, [&](size_t line, std::string_view l, const Words& t, const std::string& k) {
        if (k == "v" || k == "vn" || k == "vt") {
            size_t need = k == "vt" ? 1 : 3;
            if (t.size() - 1 < need)
                w.error(line, k + ": needs " + std::to_string(need) + " numbers, got " + std::to_string(t.size() - 1));
            for (size_t i = 1; i < t.size(); ++i) parseNumber(w, line, t[i], k.c_str());
            (k == "v" ? p.vertices : k == "vn" ? p.normals : p.texcoords)++;
        } else if (k == "f") {
            if (t.size() < 4) w.error(line, "f: a face needs at least 3 vertices, got " + std::to_string(t.size() - 1));
            for (size_t i = 1; i < t.size(); ++i) checkCorner(w, line, t[i], p);
            ++p.faces;
            p.triangles += t.size() - 3;
            if (current) current->used = true;
        } else if (k == "usemtl") {
            if (t.size() < 2) w.error(line, "usemtl: needs a material name");
            p.usemtls.push_back({line, std::string(t[1])}); // tinyobjloader takes the first word
            current = &p.usemtls.back();                     // (re-taken after each push_back)
        } else if (k == "mtllib") {
            if (t.size() < 2) w.error(line, "mtllib: needs a file name");
            p.mtllibs.push_back({line, mtllibNames(l)});
        }
        // o, g, s, l, p, vp and the rest do not change the triangles.
    });
    return p;
}

// Which MTL keys a material sets (tinyobjloader fills absent ones with its own defaults), and
// the MTL's numbers checked for being finite and >= 0.
struct MtlKeys {
    std::set<std::string> keys;
    size_t line = 0;
};

std::map<std::string, MtlKeys> scanMtl(std::string_view text, const Where& w) {
    std::map<std::string, MtlKeys> out;
    MtlKeys* cur = nullptr;
    forEachStatement(text, [&](size_t line, std::string_view l, const Words& t, const std::string& k) {
        if (k == "newmtl") {
            std::string name = restOfLine(l, "newmtl");
            cur = &out[name];
            cur->line = line;
            return;
        }
        if (!cur) return;
        if (k == "Ka" || k == "Kd" || k == "Ks" || k == "Ke" || k == "Ns") {
            if (t.size() < 2) w.error(line, k + ": needs a value");
            // "Ka spectral file" and "Ka xyz x y z" are not supported colours.
            for (size_t i = 1; i < t.size() && i <= (k == "Ns" ? 1u : 3u); ++i) {
                double v = parseNumber(w, line, t[i], k.c_str());
                if (v < 0) w.error(line, k + ": must be >= 0, got " + std::string(t[i]));
            }
            cur->keys.insert(k);
        } else if (k == "map_Kd") {
            cur->keys.insert(k);
        }
    });
    return out;
}

struct CornerKey {
    int v, t, n;
    bool operator==(const CornerKey& o) const { return v == o.v && t == o.t && n == o.n; }
};
struct CornerHash {
    size_t operator()(const CornerKey& k) const {
        return (size_t(uint32_t(k.v)) * 73856093u) ^ (size_t(uint32_t(k.t)) * 19349663u) ^ (size_t(uint32_t(k.n)) * 83492791u);
    }
};

// tinyobjloader's MTL source: every file it asks for (each name of an `mtllib` line in turn,
// until one is found) is opened here through InputFile, so a FIFO, a folder or a device is an
// error naming it, never a blocked read, and the text checked by scanMtl is the text parsed.
class MtlReader : public tinyobj::MaterialReader {
  public:
    explicit MtlReader(fs::path dir) : dir_(std::move(dir)) {}
    bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* matMap, std::string* warn, std::string* err) override {
        if (name.empty()) return false;
        const fs::path p = fs::path(name).is_absolute() ? fs::path(name) : dir_ / name;
        struct stat st {};
        if (::stat(p.c_str(), &st) != 0 && (errno == ENOENT || errno == ENOTDIR)) return false; // try the next name
        files.push_back({p, readInputFile(p, "MTL file")});
        const size_t before = materials->size();
        std::istringstream in(files.back().text);
        tinyobj::LoadMtl(matMap, materials, &in, warn, err);
        for (size_t i = before; i < materials->size(); ++i) fileOf.emplace((*materials)[i].name, p);
        return true;
    }
    struct File {
        fs::path path;
        std::string text;
    };
    std::vector<File> files;                 // in the order read
    std::map<std::string, fs::path> fileOf;  // material name -> the MTL file that defines it first

  private:
    fs::path dir_;
};

// An istream over text already in memory (no copy).
struct TextBuf : std::streambuf {
    explicit TextBuf(const std::string& text) {
        char* p = const_cast<char*>(text.data());
        setg(p, p, p + text.size());
    }
};

} // namespace

ObjData loadObj(const fs::path& file, const ObjLoadOptions& options) {
    ObjData out;
    const Where w{file.string()};
    // The text lives only for the checks: tinyobjloader reads the file itself, and the two
    // together would double the loader's peak memory.
    // One read of the checked file: the pre-scan and tinyobjloader see the same text.
    const std::string text = readInputFile(file, "OBJ file", kMaxMeshFileBytes);
    const Prescan pre = prescanObj(text, w);
    if (pre.faces == 0) fail(w.file + ": no faces (an OBJ needs at least one 'f' line)");
    if (pre.triangles > options.maxTriangles)
        fail(w.file + ": " + std::to_string(pre.triangles) + " triangles, more than the memory available allows (" +
             std::to_string(options.maxTriangles) + ")");

    const bool useMtl = options.useMtl;
    const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
    MtlReader mtlReader(dir);
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> mtls;
    std::string warn, err;
    TextBuf buf(text);
    std::istream objStream(&buf);
    if (!tinyobj::LoadObj(&attrib, &shapes, &mtls, &warn, &err, &objStream, useMtl ? &mtlReader : nullptr,
                          /*triangulate=*/true, /*default_vcols_fallback=*/false)) {
        std::replace(err.begin(), err.end(), '\n', ' ');
        fail(w.file + ": cannot parse OBJ: " + trimRight(err));
    }
    if (useMtl && warn.find("Failed to load material file") != std::string::npos) {
        // An mtllib line none of whose names exists: the first such line, for the message.
        for (const auto& [line, names] : pre.mtllibs) {
            bool found = false;
            for (const auto& f : mtlReader.files)
                for (const std::string& n : names) found = found || f.path == dir / n;
            if (found) continue;
            std::string list;
            for (const std::string& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
            w.error(line, "mtllib " + list + " not found in " + dir.string() +
                              " (give the object a 'material' to do without it)");
        }
        fail(w.file + ": an mtllib file was not found in " + dir.string());
    }

    out.inputs.push_back(file);
    for (const auto& f : mtlReader.files) out.inputs.push_back(f.path);

    // Materials: check that every used usemtl exists, then append those faces use.
    std::vector<int> sceneMaterial(mtls.size(), -1);
    std::map<std::string, MtlKeys> mtlKeys;
    std::map<std::string, fs::path>& mtlFileOf = mtlReader.fileOf;
    if (useMtl) {
        for (const auto& f : mtlReader.files)
            for (auto& [name, k] : scanMtl(f.text, Where{f.path.string()})) mtlKeys.emplace(name, k);
        std::vector<std::string> known;
        for (const auto& m : mtls) known.push_back(m.name);
        for (const Usemtl& u : pre.usemtls) {
            if (!u.used || std::find(known.begin(), known.end(), u.name) != known.end()) continue;
            if (mtlReader.files.empty() && pre.mtllibs.empty())
                w.error(u.line, "usemtl '" + u.name + "': the file names no mtllib (give the object a 'material')");
            std::string msg = "usemtl '" + u.name + "': no such material in the MTL";
            std::string near = nearestKey(u.name, known);
            if (!near.empty()) msg += "; did you mean '" + near + "'?";
            w.error(u.line, msg);
        }
    }
    std::map<std::string, int> textureOf; // map_Kd path -> texture, shared within this OBJ
    int defaultMaterial = -1;
    auto materialFor = [&](int id) -> uint32_t {
        if (!useMtl) return 0u;
        if (id < 0) { // faces before any usemtl
            if (defaultMaterial < 0) {
                out.materials.push_back(makeMaterial(kDefaultMaterialName, {}));
                defaultMaterial = int(out.materials.size() - 1);
            }
            return uint32_t(defaultMaterial);
        }
        if (size_t(id) >= mtls.size()) fail(w.file + ": material index out of range after parsing");
        if (sceneMaterial[size_t(id)] >= 0) return uint32_t(sceneMaterial[size_t(id)]);
        const tinyobj::material_t& t = mtls[size_t(id)];
        const MtlKeys& keys = mtlKeys[t.name];
        auto has = [&](const char* k) { return keys.keys.count(k) > 0; };
        auto rgb = [](const tinyobj::real_t* v) { return glm::vec3(float(v[0]), float(v[1]), float(v[2])); };
        // Absent keys take the scene defaults (ambient = diffuse), not tinyobjloader's zeros.
        MaterialKeys given;
        if (has("Kd")) given.diffuse = rgb(t.diffuse);
        if (has("Ka")) given.ambient = rgb(t.ambient);
        if (has("Ks")) given.specular = rgb(t.specular);
        if (has("Ke")) given.emission = rgb(t.emission);
        if (has("Ns")) given.shininess = float(t.shininess);
        Material m = makeMaterial(file.filename().string() + ":" + t.name, given);
        if (!t.diffuse_texname.empty()) {
            std::string texName = t.diffuse_texname;
            std::replace(texName.begin(), texName.end(), '\\', '/'); // MTL files written on Windows
            fs::path mtlDir = mtlFileOf.count(t.name) ? mtlFileOf[t.name].parent_path() : dir;
            fs::path tp = fs::path(texName).is_absolute() ? fs::path(texName) : mtlDir / texName;
            std::string key = tp.string();
            auto it = textureOf.find(key);
            if (it == textureOf.end()) {
                std::error_code ec;
                std::string where = mtlFileOf.count(t.name) ? mtlFileOf[t.name].string() : w.file;
                if (!fs::exists(fs::symlink_status(tp, ec)))
                    fail(where + ":" + std::to_string(keys.line) + ": material '" + t.name + "': map_Kd '" +
                         t.diffuse_texname + "' not found (looked for " + tp.string() + ")");
                Texture tex = loadTextureFile(tp); // sRGB for 8-bit files, linear for deeper ones
                tex.name = t.diffuse_texname;
                out.inputs.push_back(tp);
                out.textures.push_back(std::move(tex));
                it = textureOf.emplace(key, int(out.textures.size() - 1)).first;
            }
            m.texture = it->second;
        }
        out.materials.push_back(m);
        sceneMaterial[size_t(id)] = int(out.materials.size() - 1);
        return uint32_t(sceneMaterial[size_t(id)]);
    };

    const size_t nv = attrib.vertices.size() / 3, nt = attrib.texcoords.size() / 2, nn = attrib.normals.size() / 3;
    Mesh& mesh = out.mesh;
    std::vector<bool> hasFileNormal;
    std::unordered_map<CornerKey, uint32_t, CornerHash> vertexOf;
    // Sizes known from the pre-scan: no reallocation, no rehash (a corner is at least one vertex).
    vertexOf.reserve(nv);
    mesh.positions.reserve(nv);
    mesh.normals.reserve(nv);
    mesh.uvs.reserve(nv);
    hasFileNormal.reserve(nv);
    mesh.triangles.reserve(pre.triangles);
    mesh.materials.reserve(pre.triangles);
    for (const tinyobj::shape_t& shape : shapes) {
        const tinyobj::mesh_t& m = shape.mesh;
        size_t offset = 0;
        for (size_t f = 0; f < m.num_face_vertices.size(); ++f) {
            const size_t n = m.num_face_vertices[f];
            if (n != 3 || offset + 3 > m.indices.size()) fail(w.file + ": a face was not triangulated");
            glm::uvec3 tri;
            for (size_t k = 0; k < 3; ++k) {
                const tinyobj::index_t& ix = m.indices[offset + k];
                if (ix.vertex_index < 0 || size_t(ix.vertex_index) >= nv || ix.texcoord_index >= int(nt) ||
                    ix.normal_index >= int(nn) || ix.texcoord_index < -1 || ix.normal_index < -1)
                    fail(w.file + ": an index is out of range after parsing");
                CornerKey key{ix.vertex_index, ix.texcoord_index, ix.normal_index};
                auto [it, inserted] = vertexOf.try_emplace(key, uint32_t(mesh.positions.size()));
                if (inserted) {
                    const float* v = &attrib.vertices[3 * size_t(ix.vertex_index)];
                    mesh.positions.push_back({v[0], v[1], v[2]});
                    if (ix.texcoord_index >= 0) {
                        const float* t = &attrib.texcoords[2 * size_t(ix.texcoord_index)];
                        mesh.uvs.push_back({t[0], t[1]}); // OBJ's v = 0 is the bottom, as GL's t
                    } else {
                        mesh.uvs.push_back({0, 0});
                    }
                    glm::vec3 nrm(0);
                    if (ix.normal_index >= 0) {
                        const float* q = &attrib.normals[3 * size_t(ix.normal_index)];
                        nrm = {q[0], q[1], q[2]};
                    }
                    // A zero-length vn cannot be normalized: such a corner gets a computed normal.
                    float len = glm::length(nrm);
                    hasFileNormal.push_back(len > 0 && std::isfinite(len));
                    mesh.normals.push_back(hasFileNormal.back() ? nrm / len : glm::vec3(0));
                }
                tri[int(k)] = it->second;
            }
            offset += 3;
            mesh.triangles.push_back(tri);
            int id = f < m.material_ids.size() ? m.material_ids[f] : -1;
            mesh.materials.push_back(materialFor(id));
        }
    }
    if (mesh.triangles.empty()) fail(w.file + ": no faces left after triangulation");

    switch (options.normals) {
    case NormalMode::File: {
        if (std::find(hasFileNormal.begin(), hasFileNormal.end(), false) == hasFileNormal.end()) break;
        std::vector<glm::vec3> given = mesh.normals;
        computeSmoothNormals(mesh); // for the corners without vn
        for (size_t v = 0; v < given.size(); ++v)
            if (hasFileNormal[v]) mesh.normals[v] = given[v];
        break;
    }
    case NormalMode::Smooth: computeSmoothNormals(mesh); break;
    case NormalMode::Flat: makeFlat(mesh); break;
    }
    computeFaceNormals(mesh);
    return out;
}

} // namespace core
