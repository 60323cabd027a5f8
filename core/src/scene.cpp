// The scene loader: strict JSON (docs/scene-format.md). Everything is validated and counted before
// anything large is allocated, and the scene is built in a local that is returned only when
// complete, so no partial scene ever escapes.
#include "core/scene.h"

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "core/enum_parse.h"
#include "core/error.h"
#include "core/limits.h"
#include "core/input_file.h"
#include "core/image.h"
#include "core/obj.h"
#include "core/shapes.h"
#include "json_reader.h"
#include "texture_file.h"

namespace core {

namespace fs = std::filesystem;
using json_reader::Json;

// ---------------------------------------------------------------------------------------------
// Scene queries

size_t Scene::triangleCount() const {
    size_t n = 0;
    for (const Object& o : objects) n += o.mesh.triangleCount();
    return n;
}

size_t Scene::vertexCount() const {
    size_t n = 0;
    for (const Object& o : objects) n += o.mesh.vertexCount();
    return n;
}

Bounds Scene::worldBounds() const {
    Bounds b;
    for (const Object& o : objects) b.extend(meshBounds(o.mesh));
    return b;
}

void setImageSize(Scene& scene, int width, int height) {
    checkImageSize(width, height);
    scene.width = width;
    scene.height = height;
}

int defaultMaterialIndex(Scene& scene) {
    for (size_t i = 0; i < scene.materials.size(); ++i)
        if (scene.materials[i].name == kDefaultMaterialName) return int(i);
    scene.materials.push_back(makeMaterial(kDefaultMaterialName, {}));
    return int(scene.materials.size() - 1);
}

Mesh mergeObj(Scene& scene, ObjData data, std::optional<int> materialOverride) {
    const int textureBase = int(scene.textures.size());
    for (Texture& t : data.textures) scene.textures.push_back(std::move(t));
    scene.inputs.insert(scene.inputs.end(), data.inputs.begin(), data.inputs.end());
    std::vector<uint32_t> index; // the OBJ's material -> the scene's
    for (Material& m : data.materials) {
        if (m.name == kDefaultMaterialName) {
            index.push_back(uint32_t(defaultMaterialIndex(scene)));
            continue;
        }
        if (m.texture >= 0) m.texture += textureBase;
        scene.materials.push_back(std::move(m));
        index.push_back(uint32_t(scene.materials.size() - 1));
    }
    for (uint32_t& m : data.mesh.materials) {
        SD_CHECK(materialOverride || m < index.size()); // loadObj without the MTL needs an override
        m = materialOverride ? uint32_t(*materialOverride) : index[m];
    }
    return std::move(data.mesh);
}

size_t availableMemoryBytes() {
    size_t avail = SIZE_MAX;
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    size_t value = 0;
    std::string unit;
    while (meminfo >> key >> value >> unit) {
        if (key == "MemAvailable:") {
            avail = value * 1024;
            break;
        }
    }
    // A cgroup (container) limit can be far below the machine's free memory.
    std::ifstream maxFile("/sys/fs/cgroup/memory.max"), curFile("/sys/fs/cgroup/memory.current");
    std::string maxText;
    size_t current = 0;
    if (maxFile >> maxText && maxText != "max" && curFile >> current) {
        size_t limit = std::strtoull(maxText.c_str(), nullptr, 10);
        avail = std::min(avail, limit > current ? limit - current : 0);
    }
    return avail;
}

// ---------------------------------------------------------------------------------------------
// nearestKey: Levenshtein distance, case-insensitive

namespace {

size_t editDistance(std::string_view a, std::string_view b) {
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            bool same = std::tolower((unsigned char)a[i - 1]) == std::tolower((unsigned char)b[j - 1]);
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
        }
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

} // namespace

std::string nearestKey(std::string_view word, const std::vector<std::string>& candidates) {
    // Bounded work: a word or candidate longer than kMaxSuggestLength gets no suggestion (a typo in
    // a 5,000-character name is no typo), a candidate whose length alone puts it out of reach is
    // skipped, and the search stops after kMaxSuggestWork cells of edit-distance tables, so any
    // number of names costs at most milliseconds. The same inputs give the same answer every time.
    if (word.size() > kMaxSuggestLength) return "";
    const size_t reach = std::max<size_t>(2, word.size() / 3);
    std::string best;
    size_t bestDist = SIZE_MAX;
    size_t work = 0;
    for (const std::string& c : candidates) {
        if (c.size() > kMaxSuggestLength) continue;
        if ((c.size() > word.size() ? c.size() - word.size() : word.size() - c.size()) > reach) continue;
        work += (word.size() + 1) * (c.size() + 1);
        if (work > kMaxSuggestWork) break;
        size_t d = editDistance(word, c);
        if (d < bestDist) {
            bestDist = d;
            best = c;
        }
    }
    // Close enough to be a typo: up to 2 edits, or a third of the word for long keys, and never
    // a replacement of the whole word.
    size_t allowed = std::max<size_t>(2, word.size() / 3);
    if (best.empty() || bestDist > allowed || bestDist >= std::max(word.size(), best.size())) return "";
    return best;
}

namespace {

// The strict JSON reader (json_reader.h): the file's values read with their JSON pointers.
using json_reader::Ctx;
using json_reader::fmtNum;
using json_reader::joinNames;
using json_reader::JsonObject;
using json_reader::jsonPointerChild;
using json_reader::parseText;
using json_reader::squote;
using json_reader::typeName;

// ---------------------------------------------------------------------------------------------
// The parts of a scene

struct TextureSpec {
    std::string path;       // JSON path, for messages
    std::string fileAsWritten;
    fs::path file;          // resolved
    bool checker = false;
    glm::ivec2 squares{8, 8};
    glm::vec3 colorA{1}, colorB{0};
    glm::ivec2 resolution{256, 256};
    std::optional<ColorSpace> colorSpace; // unset: by the file's pixel format (loadTextureFile)
    Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
    Filter minFilter = Filter::Linear, magFilter = Filter::Linear;
    float maxAnisotropy = 1;
    glm::vec4 border{0, 0, 0, 1};
};

Wrap parseWrap(const Ctx& ctx, const Json& j, const std::string& path) {
    return *valueOf(kWrapNames, ctx.choice(j, path, namesOf(kWrapNames)));
}

// Minification takes the two plain filters and the four mipmapped ones; magnification the plain two.
Filter parseFilter(const Ctx& ctx, const Json& j, const std::string& path, bool minification) {
    const auto names = namesOf(kFilterNames, minification ? std::size(kFilterNames) : kMagnificationFilterCount);
    return *valueOf(kFilterNames, ctx.choice(j, path, names));
}

fs::path resolve(const Ctx& ctx, const std::string& written) {
    fs::path p(written);
    return p.is_absolute() ? p : ctx.baseDir / p;
}

void requireFile(const Ctx& ctx, const std::string& path, const std::string& written, const fs::path& file) {
    std::error_code ec;
    if (!fs::exists(file, ec))
        ctx.error(path, "file not found: " + squote(written) + " (looked for " + file.string() + ": " + whyNotFound(file) + ")");
    if (!fs::is_regular_file(file, ec)) ctx.error(path, "not a regular file: " + squote(written));
}

TextureSpec parseTexture(const Ctx& ctx, const Json& j, const std::string& path) {
    JsonObject o(ctx, j, path,
          {"file", "checker", "wrap_s", "wrap_t", "min_filter", "mag_filter", "max_anisotropy", "border_color", "colorspace"});
    TextureSpec t;
    t.path = path;
    if (o.has("file") == o.has("checker")) ctx.error(path, "a texture needs exactly one of 'file' or 'checker'");
    if (o.has("file")) {
        t.fileAsWritten = ctx.string(o["file"], o.at("file"));
        if (t.fileAsWritten.empty()) ctx.error(o.at("file"), "the file name is empty");
        t.file = resolve(ctx, t.fileAsWritten);
        requireFile(ctx, o.at("file"), t.fileAsWritten, t.file);
        // Without "colorspace" the file's pixel format decides when it is read (8-bit: sRGB,
        // deeper: linear), as the spec's "srgb (default for 8-bit images)" says.
        if (o.has("colorspace"))
            t.colorSpace = ctx.choice(o["colorspace"], o.at("colorspace"), {"srgb", "linear"}) == "srgb"
                               ? ColorSpace::Srgb
                               : ColorSpace::Linear;
    } else {
        t.checker = true;
        if (o.has("colorspace"))
            ctx.error(o.at("colorspace"), "'colorspace' applies to texture files; checker colours are linear");
        std::string cp = o.at("checker");
        JsonObject c(ctx, o["checker"], cp, {"squares", "colors", "resolution"});
        auto ivec2 = [&](const char* key, long hi) {
            const Json& v = c[key];
            std::string p = c.at(key);
            ctx.array(v, p, 2, "two integers");
            return glm::ivec2(ctx.integer(v[0], jsonPointerChild(p, 0), 1, hi),
                              ctx.integer(v[1], jsonPointerChild(p, 1), 1, hi));
        };
        if (c.has("squares")) t.squares = ivec2("squares", kMaxTextureSize);
        if (c.has("resolution")) t.resolution = ivec2("resolution", kMaxTextureSize);
        if (c.has("colors")) {
            const Json& v = c["colors"];
            std::string p = c.at("colors");
            ctx.array(v, p, 2, "two colours [[r, g, b], [r, g, b]]");
            t.colorA = ctx.color(v[0], jsonPointerChild(p, 0));
            t.colorB = ctx.color(v[1], jsonPointerChild(p, 1));
        }
    }
    if (o.has("wrap_s")) t.wrapS = parseWrap(ctx, o["wrap_s"], o.at("wrap_s"));
    if (o.has("wrap_t")) t.wrapT = parseWrap(ctx, o["wrap_t"], o.at("wrap_t"));
    if (o.has("min_filter")) t.minFilter = parseFilter(ctx, o["min_filter"], o.at("min_filter"), true);
    if (o.has("mag_filter")) t.magFilter = parseFilter(ctx, o["mag_filter"], o.at("mag_filter"), false);
    if (o.has("max_anisotropy")) {
        // GL_TEXTURE_MAX_ANISOTROPY: 1 (isotropic) up to 16, the largest value GL requires to be accepted.
        const double a = ctx.number(o["max_anisotropy"], o.at("max_anisotropy"));
        if (!(a >= 1.0 && a <= kMaxAnisotropy))
            ctx.error(o.at("max_anisotropy"), "max_anisotropy " + fmtNum(a) + " is outside 1 .. " + fmtNum(kMaxAnisotropy));
        t.maxAnisotropy = float(a);
    }
    if (o.has("border_color")) {
        const Json& v = o["border_color"];
        std::string p = o.at("border_color");
        ctx.array(v, p, 4, "[r, g, b, a]");
        for (size_t k = 0; k < 4; ++k) {
            t.border[int(k)] = ctx.real(v[k], jsonPointerChild(p, k));
            if (t.border[int(k)] < 0) ctx.error(jsonPointerChild(p, k), "colour components must be >= 0");
            if (t.border[int(k)] > kMaxColor)
                ctx.error(jsonPointerChild(p, k), "over the limit of " + fmtNum(kMaxColor) + " for a colour");
        }
    }
    return t;
}

Material parseMaterial(const Ctx& ctx, const std::string& name, const Json& j, const std::string& path,
                       std::optional<TextureSpec>& texture) {
    JsonObject o(ctx, j, path, {"ambient", "diffuse", "specular", "shininess", "emission", "texture"});
    MaterialKeys k;
    if (o.has("diffuse")) k.diffuse = ctx.color(o["diffuse"], o.at("diffuse"));
    if (o.has("ambient")) k.ambient = ctx.color(o["ambient"], o.at("ambient"));
    if (o.has("specular")) k.specular = ctx.color(o["specular"], o.at("specular"));
    if (o.has("emission")) k.emission = ctx.color(o["emission"], o.at("emission"));
    if (o.has("shininess")) k.shininess = ctx.nonNegative(o["shininess"], o.at("shininess"), kMaxExponent);
    if (o.has("texture")) texture = parseTexture(ctx, o["texture"], o.at("texture"));
    return makeMaterial(name, k);
}

Light parseLight(const Ctx& ctx, const Json& j, const std::string& path) {
    if (!j.is_object()) ctx.error(path, std::string("expected an object, got ") + typeName(j));
    if (!j.contains("type")) ctx.error(path, "missing key 'type' (" + joinedNames(kLightTypeNames, " or ") + ")");
    std::string type = ctx.choice(j.at("type"), jsonPointerChild(path, "type"), namesOf(kLightTypeNames));
    // The keys each type takes. No default: a type added to LightType fails to build until it says.
    std::vector<std::string> keys = {"type", "color", "intensity"};
    switch (*valueOf(kLightTypeNames, type)) {
    case LightType::Ambient: break;
    case LightType::Point: keys.insert(keys.end(), {"diffuse", "specular", "position", "attenuation"}); break;
    case LightType::Spot:
        keys.insert(keys.end(), {"diffuse", "specular", "position", "attenuation", "direction", "inner_angle",
                                 "outer_angle", "exponent"});
        break;
    case LightType::Distant: keys.insert(keys.end(), {"diffuse", "specular", "direction"}); break;
    }
    JsonObject o(ctx, j, path, keys);

    Light l;
    float intensity = o.has("intensity") ? ctx.nonNegative(o["intensity"], o.at("intensity"), kMaxColor) : 1.0f;
    glm::vec3 color(1);
    if (o.has("color")) color = ctx.color(o["color"], o.at("color"));
    if (type == "ambient") {
        l.type = *valueOf(kLightTypeNames, type);
        l.color = color * intensity;
        l.diffuse = l.specular = glm::vec3(0);
        finalizeLight(l);
        return l;
    }
    // `color` stands for diffuse and specular together; giving both ways is ambiguous.
    for (const char* k : {"diffuse", "specular"})
        if (o.has("color") && o.has(k))
            ctx.error(o.at(k), std::string("give either 'color' or '") + k + "', not both ('color' sets diffuse and specular)");
    l.diffuse = (o.has("diffuse") ? ctx.color(o["diffuse"], o.at("diffuse")) : color) * intensity;
    l.specular = (o.has("specular") ? ctx.color(o["specular"], o.at("specular")) : color) * intensity;
    l.color = glm::vec3(0);
    if (type == "point" || type == "spot") {
        l.position = ctx.point(o.require("position"), o.at("position"));
        if (o.has("attenuation")) {
            l.attenuation = ctx.vec3(o["attenuation"], o.at("attenuation"));
            for (int k = 0; k < 3; ++k) {
                std::string pk = jsonPointerChild(o.at("attenuation"), size_t(k));
                if (l.attenuation[k] < 0) ctx.error(pk, "attenuation factors must be >= 0");
                // 0, or within a range where 1 / attenuation stays a bounded factor (docs/hardening.md).
                if (l.attenuation[k] != 0 && (l.attenuation[k] < float(kMinAttenuation) || l.attenuation[k] > kMaxAttenuation))
                    ctx.error(pk, fmtNum(l.attenuation[k]) + " is out of range: an attenuation factor is 0 or within " +
                                      fmtNum(kMinAttenuation) + " .. " + fmtNum(kMaxAttenuation));
            }
            if (l.attenuation == glm::vec3(0)) ctx.error(o.at("attenuation"), "attenuation factors must not all be 0");
        }
    }
    if (type == "spot" || type == "distant") l.direction = ctx.direction(o.require("direction"), o.at("direction"));
    l.type = *valueOf(kLightTypeNames, type);
    if (type == "spot") {
        l.innerAngle = ctx.real(o.require("inner_angle"), o.at("inner_angle"));
        l.outerAngle = ctx.real(o.require("outer_angle"), o.at("outer_angle"));
        if (l.innerAngle < 0 || l.innerAngle > 90)
            ctx.error(o.at("inner_angle"), fmtNum(l.innerAngle) + " is out of range: 0 <= inner_angle <= outer_angle <= 90");
        if (l.outerAngle < l.innerAngle || l.outerAngle > 90)
            ctx.error(o.at("outer_angle"), fmtNum(l.outerAngle) + " is out of range: 0 <= inner_angle <= outer_angle <= 90");
        if (o.has("exponent")) l.exponent = ctx.nonNegative(o["exponent"], o.at("exponent"), kMaxExponent);
    }
    finalizeLight(l);
    return l;
}

Camera parseCamera(const Ctx& ctx, const Json& j, const std::string& path) {
    JsonObject o(ctx, j, path, {"eye", "target", "up", "fovy", "near", "far"});
    Camera c;
    if (o.has("eye")) c.eye = ctx.point(o["eye"], o.at("eye"));
    if (o.has("target")) c.target = ctx.point(o["target"], o.at("target"));
    if (o.has("up")) c.up = ctx.direction(o["up"], o.at("up"));
    if (o.has("fovy")) {
        c.fovy = ctx.real(o["fovy"], o.at("fovy"));
        if (!(c.fovy >= float(kMinFovy) && c.fovy < 180))
            ctx.error(o.at("fovy"), fmtNum(c.fovy) + " is out of range: fovy in [" + fmtNum(kMinFovy) + ", 180) degrees");
    }
    if (o.has("near")) c.near = ctx.length(o["near"], o.at("near"));
    if (o.has("far")) {
        c.far = ctx.real(o["far"], o.at("far"));
        if (c.far > kMaxFar) ctx.error(o.at("far"), fmtNum(c.far) + " is out of range: far <= " + fmtNum(kMaxFar));
    }
    if (!(c.far > c.near)) ctx.error(o.has("far") ? o.at("far") : o.at("near"), "must have 0 < near < far (near " + fmtNum(c.near) + ", far " + fmtNum(c.far) + ")");
    glm::dvec3 f = glm::dvec3(c.target) - glm::dvec3(c.eye);
    if (!(glm::length(f) > 0)) ctx.error(o.at("target"), "eye and target must differ");
    if (glm::length(f) < double(float(kMinLength)))
        ctx.error(o.at("target"), "eye and target must be at least " + fmtNum(kMinLength) + " apart, got " +
                                      fmtNum(glm::length(f)));
    glm::dvec3 up(c.up);
    if (!(glm::length(up) > 0)) ctx.error(o.at("up"), "'up' must not be zero");
    if (glm::length(glm::cross(glm::normalize(f), glm::normalize(up))) < 1e-6)
        ctx.error(o.at("up"), "'up' must not be parallel to the view direction (target - eye)");
    return c;
}

// The model matrix of a "transform" object: T * R * S, or the row-major "matrix".
glm::mat4 parseTransform(const Ctx& ctx, const Json& j, const std::string& path) {
    JsonObject o(ctx, j, path, {"scale", "rotate", "translate", "matrix"});
    glm::dmat4 m(1.0);
    if (o.has("matrix")) {
        for (const char* k : {"scale", "rotate", "translate"})
            if (o.has(k)) ctx.error(o.at(k), "'matrix' cannot be combined with 'scale', 'rotate' or 'translate'");
        const Json& a = o["matrix"];
        std::string p = o.at("matrix");
        ctx.array(a, p, 16, "16 numbers (row-major)");
        for (size_t r = 0; r < 4; ++r)
            for (size_t c = 0; c < 4; ++c) m[int(c)][int(r)] = ctx.real(a[r * 4 + c], jsonPointerChild(p, r * 4 + c));
        if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
            ctx.error(p, "the last row must be [0, 0, 0, 1] (an affine transform)");
        glm::dmat3 l(m);
        for (int c = 0; c < 3; ++c) {
            if (std::fabs(m[3][c]) > kMaxCoordinate)
                ctx.error(jsonPointerChild(p, size_t(c * 4 + 3)), fmtNum(m[3][c]) + " is out of range: a translation within +-" +
                                                                      fmtNum(kMaxCoordinate));
            double len = glm::length(l[c]);
            if (len > kMaxCoordinate || (len > 0 && len < double(float(kMinLength))))
                ctx.error(p, "column " + std::to_string(c) + " of the matrix has length " + fmtNum(len) +
                                 ": each column's scale must be within " + fmtNum(kMinLength) + " .. " + fmtNum(kMaxCoordinate));
        }
        double scale = glm::length(l[0]) * glm::length(l[1]) * glm::length(l[2]);
        if (!(scale > 0) || !(std::fabs(glm::determinant(l)) > 1e-12 * scale))
            ctx.error(p, "the matrix is singular (normals need its inverse)");
        return glm::mat4(m);
    }
    glm::dvec3 s(1.0);
    if (o.has("scale")) {
        std::string p = o.at("scale");
        if (o["scale"].is_number()) s = glm::dvec3(ctx.real(o["scale"], p));
        else if (o["scale"].is_array()) s = glm::dvec3(ctx.vec3(o["scale"], p));
        else ctx.error(p, std::string("expected a number or [sx, sy, sz], got ") + typeName(o["scale"]));
        if (s.x == 0 || s.y == 0 || s.z == 0) ctx.error(p, "a scale must not be zero (normals need the inverse)");
        for (int k = 0; k < 3; ++k)
            if (std::fabs(s[k]) < double(float(kMinLength)) || std::fabs(s[k]) > kMaxCoordinate)
                ctx.error(p, fmtNum(s[k]) + " is out of range: a scale's magnitude within " + fmtNum(kMinLength) + " .. " +
                                 fmtNum(kMaxCoordinate));
    }
    glm::dmat4 r(1.0);
    if (o.has("rotate")) {
        const Json& a = o["rotate"];
        std::string p = o.at("rotate");
        if (!a.is_array()) ctx.error(p, std::string("expected a list of [angle, ax, ay, az], got ") + typeName(a));
        if (!a.empty() && a[0].is_number())
            ctx.error(p, "expected a list of rotations: write [[angle, ax, ay, az]] for one");
        for (size_t i = 0; i < a.size(); ++i) {
            std::string pi = jsonPointerChild(p, i);
            ctx.array(a[i], pi, 4, "[angle, ax, ay, az]");
            double angle = ctx.real(a[i][0], jsonPointerChild(pi, 0));
            glm::dvec3 axis(ctx.real(a[i][1], jsonPointerChild(pi, 1)), ctx.real(a[i][2], jsonPointerChild(pi, 2)),
                            ctx.real(a[i][3], jsonPointerChild(pi, 3)));
            if (!(glm::length(axis) > 0)) ctx.error(pi, "the rotation axis must not be zero");
            if (glm::length(axis) < double(float(kMinLength)) || glm::length(axis) > kMaxCoordinate)
                ctx.error(pi, "the rotation axis's length must be within " + fmtNum(kMinLength) + " .. " + fmtNum(kMaxCoordinate));
            // Applied in order: the first rotation acts on the object first.
            r = glm::rotate(glm::dmat4(1.0), glm::radians(angle), glm::normalize(axis)) * r;
        }
    }
    glm::dvec3 t(0.0);
    if (o.has("translate")) t = glm::dvec3(ctx.point(o["translate"], o.at("translate")));
    m = glm::translate(glm::dmat4(1.0), t) * r * glm::scale(glm::dmat4(1.0), s);
    return glm::mat4(m);
}

// What an "objects" entry asks for, validated; meshes are built once everything is counted.
struct ObjectSpec {
    std::string path;
    Shape shape = Shape::Mesh;
    int material = -1;          // -1: none named (default material, or the OBJ's own)
    glm::mat4 worldFromObject{1};
    bool transformed = false;   // a "transform" key was given
    size_t triangles = 0;       // from the documented formulas (0 for meshes until parsed)
    ShapeParams p;
    std::string fileAsWritten;
    fs::path file;
};

// The scene file's shape names, in enum order.
std::vector<std::string> shapeNames() {
    std::vector<std::string> names;
    for (Shape k : kAllShapes) names.push_back(toString(k));
    return names;
}

ObjectSpec parseObject(const Ctx& ctx, const Json& j, const std::string& path,
                       const std::map<std::string, int>& materialIndex,
                       const std::vector<std::string>& materialNames) {
    if (!j.is_object()) ctx.error(path, std::string("expected an object, got ") + typeName(j));
    const std::vector<std::string> kShapes = shapeNames();
    if (!j.contains("shape")) ctx.error(path, "missing key 'shape' (" + joinNames(kShapes) + ")");
    ObjectSpec s;
    s.path = path;
    const std::string shape = ctx.choice(j.at("shape"), jsonPointerChild(path, "shape"), kShapes);
    s.shape = kAllShapes[std::find(kShapes.begin(), kShapes.end(), shape) - kShapes.begin()];
    std::vector<std::string> keys = {"shape", "material", "transform"};
    if (s.shape == Shape::Sphere) keys.insert(keys.end(), {"center", "radius", "segments", "rings"});
    if (s.shape == Shape::Plane) keys.insert(keys.end(), {"size", "subdivisions"});
    if (s.shape == Shape::Cube) keys.insert(keys.end(), {"size", "subdivisions"});
    if (s.shape == Shape::Torus) keys.insert(keys.end(), {"major_radius", "minor_radius", "segments", "rings"});
    if (s.shape == Shape::Cylinder) keys.insert(keys.end(), {"radius", "height", "segments", "rings", "caps"});
    if (s.shape == Shape::Quad) keys.insert(keys.end(), {"positions", "uvs"});
    if (s.shape == Shape::Mesh) keys.insert(keys.end(), {"file", "normals"});
    JsonObject o(ctx, j, path, keys);

    if (o.has("material")) {
        std::string name = ctx.string(o["material"], o.at("material"));
        auto it = materialIndex.find(name);
        if (it == materialIndex.end()) {
            std::string msg = "no material named " + squote(name);
            std::string near = nearestKey(name, materialNames);
            if (!near.empty()) msg += "; did you mean " + squote(near) + "?";
            else if (materialNames.empty()) msg += " (the scene defines no materials)";
            else msg += " (defined: " + joinNames(materialNames) + ")";
            ctx.error(o.at("material"), msg);
        }
        s.material = it->second;
    }
    if (o.has("transform")) s.worldFromObject = parseTransform(ctx, o["transform"], o.at("transform"));
    s.transformed = o.has("transform");

    const long kMaxT = long(kMaxTessellation);
    auto tess = [&](const char* key, int& value, long lo) {
        if (o.has(key)) value = ctx.integer(o[key], o.at(key), lo, kMaxT);
    };
    if (s.shape == Shape::Sphere) {
        if (o.has("center")) s.p.center = ctx.point(o["center"], o.at("center"));
        if (o.has("radius")) s.p.radius = ctx.length(o["radius"], o.at("radius"));
        tess("segments", s.p.segments, 3);
        tess("rings", s.p.rings, 2);
        s.triangles = sphereTriangles(s.p.segments, s.p.rings);
    } else if (s.shape == Shape::Plane) {
        if (o.has("size")) {
            const Json& v = o["size"];
            std::string p = o.at("size");
            if (v.is_number()) s.p.planeSize = glm::vec2(ctx.length(v, p));
            else {
                ctx.array(v, p, 2, "a number or [width, depth]");
                s.p.planeSize = {ctx.length(v[0], jsonPointerChild(p, 0)), ctx.length(v[1], jsonPointerChild(p, 1))};
            }
        }
        if (o.has("subdivisions")) {
            const Json& v = o["subdivisions"];
            std::string p = o.at("subdivisions");
            if (v.is_number()) s.p.planeSubdivisions = glm::ivec2(ctx.integer(v, p, 1, kMaxT));
            else {
                ctx.array(v, p, 2, "an integer or [nx, nz]");
                s.p.planeSubdivisions = {ctx.integer(v[0], jsonPointerChild(p, 0), 1, kMaxT),
                          ctx.integer(v[1], jsonPointerChild(p, 1), 1, kMaxT)};
            }
        }
        s.triangles = planeTriangles(s.p.planeSubdivisions);
    } else if (s.shape == Shape::Cube) {
        if (o.has("size")) s.p.size = ctx.length(o["size"], o.at("size"));
        tess("subdivisions", s.p.subdivisions, 1);
        s.triangles = cubeTriangles(s.p.subdivisions);
    } else if (s.shape == Shape::Torus) {
        if (o.has("major_radius")) s.p.majorRadius = ctx.length(o["major_radius"], o.at("major_radius"));
        if (o.has("minor_radius")) s.p.minorRadius = ctx.length(o["minor_radius"], o.at("minor_radius"));
        if (!(s.p.minorRadius < s.p.majorRadius))
            ctx.error(o.has("minor_radius") ? o.at("minor_radius") : o.at("major_radius"),
                      "a torus needs 0 < minor_radius < major_radius (minor " + fmtNum(s.p.minorRadius) +
                          ", major " + fmtNum(s.p.majorRadius) + ")");
        tess("segments", s.p.segments, 3);
        tess("rings", s.p.rings, 3);
        s.triangles = torusTriangles(s.p.segments, s.p.rings);
    } else if (s.shape == Shape::Cylinder) {
        s.p.rings = 1;
        if (o.has("radius")) s.p.radius = ctx.length(o["radius"], o.at("radius"));
        if (o.has("height")) s.p.height = ctx.length(o["height"], o.at("height"));
        tess("segments", s.p.segments, 3);
        tess("rings", s.p.rings, 1);
        if (o.has("caps")) s.p.caps = ctx.boolean(o["caps"], o.at("caps"));
        s.triangles = cylinderTriangles(s.p.segments, s.p.rings, s.p.caps);
    } else if (s.shape == Shape::Quad) {
        if (o.has("positions")) {
            const Json& v = o["positions"];
            std::string p = o.at("positions");
            ctx.array(v, p, 4, "four corners (top-left, top-right, bottom-left, bottom-right)");
            for (size_t k = 0; k < 4; ++k) s.p.corners[k] = ctx.point(v[k], jsonPointerChild(p, k));
        }
        if (o.has("uvs")) {
            const Json& v = o["uvs"];
            std::string p = o.at("uvs");
            ctx.array(v, p, 4, "four [s, t] pairs");
            for (size_t k = 0; k < 4; ++k) {
                s.p.uvs[k] = ctx.vec2(v[k], jsonPointerChild(p, k));
                for (int c = 0; c < 2; ++c)
                    if (std::fabs(s.p.uvs[k][c]) > kMaxUv)
                        ctx.error(jsonPointerChild(jsonPointerChild(p, k), size_t(c)),
                                  fmtNum(s.p.uvs[k][c]) + " is out of range: texture coordinates within +-" + fmtNum(kMaxUv));
            }
        }
        glm::dvec3 c[4];
        for (int k = 0; k < 4; ++k) c[k] = glm::dvec3(s.p.corners[k]);
        glm::dvec3 n1 = glm::cross(c[2] - c[0], c[1] - c[0]), n2 = glm::cross(c[2] - c[1], c[3] - c[1]);
        if (!(glm::length(n1) > 0) || !(glm::length(n2) > 0))
            ctx.error(o.has("positions") ? o.at("positions") : path, "the quad's corners make a degenerate triangle");
        s.triangles = 2;
    } else { // mesh
        s.fileAsWritten = ctx.string(o.require("file"), o.at("file"));
        if (s.fileAsWritten.empty()) ctx.error(o.at("file"), "the file name is empty");
        s.file = resolve(ctx, s.fileAsWritten);
        requireFile(ctx, o.at("file"), s.fileAsWritten, s.file);
        if (o.has("normals")) {
            std::string n = ctx.choice(o["normals"], o.at("normals"), {"file", "smooth", "flat"});
            s.p.normals = n == "file" ? NormalMode::File : n == "smooth" ? NormalMode::Smooth : NormalMode::Flat;
        }
    }
    return s;
}

} // namespace

std::vector<ShapeParameter> shapeParameters(const Object& s) {
    std::vector<ShapeParameter> out;
    auto num = [&](const char* key, std::vector<double> v, int columns = 0) { out.push_back({key, std::move(v), columns, false, ""}); };
    auto v3 = [](glm::vec3 v) { return std::vector<double>{v.x, v.y, v.z}; };
    if (s.shape == Shape::Sphere) {
        num("center", v3(s.params.center));
        num("radius", {s.params.radius});
        num("segments", {double(s.params.segments)});
        num("rings", {double(s.params.rings)});
    } else if (s.shape == Shape::Plane) {
        num("size", {s.params.planeSize.x, s.params.planeSize.y});
        num("subdivisions", {double(s.params.planeSubdivisions.x), double(s.params.planeSubdivisions.y)});
    } else if (s.shape == Shape::Cube) {
        num("size", {s.params.size});
        num("subdivisions", {double(s.params.subdivisions)});
    } else if (s.shape == Shape::Torus) {
        num("major_radius", {s.params.majorRadius});
        num("minor_radius", {s.params.minorRadius});
        num("segments", {double(s.params.segments)});
        num("rings", {double(s.params.rings)});
    } else if (s.shape == Shape::Cylinder) {
        num("radius", {s.params.radius});
        num("height", {s.params.height});
        num("segments", {double(s.params.segments)});
        num("rings", {double(s.params.rings)});
        out.push_back({"caps", {s.params.caps ? 1.0 : 0.0}, 0, true, ""});
    } else if (s.shape == Shape::Quad) {
        std::vector<double> p, t;
        for (int k = 0; k < 4; ++k) {
            p.insert(p.end(), {s.params.corners[k].x, s.params.corners[k].y, s.params.corners[k].z});
            t.insert(t.end(), {s.params.uvs[k].x, s.params.uvs[k].y});
        }
        num("positions", p, 3);
        num("uvs", t, 2);
    } else {
        out.push_back({"file", {}, 0, false, s.source});
        const char* n = s.params.normals == NormalMode::File ? "file" : s.params.normals == NormalMode::Smooth ? "smooth" : "flat";
        out.push_back({"normals", {}, 0, false, n});
    }
    return out;
}

namespace {

std::string mib(double bytes) { return fmtNum(std::round(bytes / (1024.0 * 1024.0))) + " MiB"; }

// Texels a texture holds: level 0, and with a mipmapped min filter the rest of its chain.
size_t texelCount(int width, int height, Filter minFilter) {
    size_t n = 0;
    const int levels = isMipmapped(minFilter) ? mipLevelCount(width, height) : 1;
    for (int d = 0; d < levels; ++d) {
        const glm::ivec2 s = mipLevelSize(width, height, d);
        n += size_t(s.x) * size_t(s.y);
    }
    return n;
}

// Texture memory of a scene: every mip level of every texture at 16 bytes a texel (float RGBA, as
// core and GL hold them), at most 2 GiB (docs/scene-format.md "Limits"). Checked per texture before
// its texels or its chain are allocated.
constexpr uint64_t kMaxTextureBytes = uint64_t(2) << 30;
constexpr uint64_t kBytesPerTexel = 4 * sizeof(float);

void checkTextureMemory(const Ctx& ctx, const std::string& path, const std::string& name, glm::ivec2 size,
                        Filter minFilter, size_t& texelsSoFar) {
    const size_t own = texelCount(size.x, size.y, minFilter);
    texelsSoFar += own;
    if (double(texelsSoFar) * double(kBytesPerTexel) > double(kMaxTextureBytes))
        ctx.error(path, "texture " + squote(name) + " (" + std::to_string(size.x) + " x " + std::to_string(size.y) +
                            (isMipmapped(minFilter) ? " with its mip chain" : "") + ", " +
                            mib(double(own) * double(kBytesPerTexel)) + ") takes the scene's textures to " +
                            mib(double(texelsSoFar) * double(kBytesPerTexel)) + ", over the limit of " +
                            mib(double(kMaxTextureBytes)) + " of texture memory (all levels of all textures, " +
                            std::to_string(kBytesPerTexel) + " bytes a texel)");
}

// Refuses a scene whose data would not fit: checked before the allocation it guards.
void checkMemory(const Ctx& ctx, const std::string& path, size_t triangles, size_t texels, size_t budget) {
    // GL draws take the index count as a GLsizei (int): 3 * triangles must stay below 2^31.
    const size_t kMaxTotalTriangles = size_t(INT32_MAX) / 3;
    double need = double(triangles) * double(kBytesPerTriangle) + double(texels) * 2.0 * sizeof(glm::vec4);
    if (triangles > kMaxTotalTriangles)
        ctx.error(path, "the scene would hold " + std::to_string(triangles) + " triangles, more than the limit of " +
                            std::to_string(kMaxTotalTriangles));
    if (need > double(budget))
        ctx.error(path, "the scene would hold " + std::to_string(triangles) + " triangles and " + std::to_string(texels) +
                            " texels (about " + mib(need) + " with the renderers' copies), more than the " +
                            mib(double(budget)) + " of memory available");
}

Scene buildScene(const Json& root, const Ctx& ctx) {
    Scene scene;
    JsonObject top(ctx, root, "", {"image", "camera", "specular_model", "two_sided", "materials", "lights", "objects"});

    if (top.has("image")) {
        JsonObject im(ctx, top["image"], top.at("image"), {"width", "height", "background"});
        if (im.has("width")) scene.width = ctx.integer(im["width"], im.at("width"), 1, kMaxImageSize);
        if (im.has("height")) scene.height = ctx.integer(im["height"], im.at("height"), 1, kMaxImageSize);
        if (im.has("background")) scene.background = ctx.color(im["background"], im.at("background"));
    }
    if (top.has("camera")) scene.camera = parseCamera(ctx, top["camera"], top.at("camera"));
    if (top.has("specular_model"))
        scene.specularModel =
            *valueOf(kSpecularModelNames, ctx.choice(top["specular_model"], top.at("specular_model"), namesOf(kSpecularModelNames)));
    if (top.has("two_sided")) scene.twoSided = ctx.boolean(top["two_sided"], top.at("two_sided"));

    // Materials, with their textures validated now and read later.
    std::map<std::string, int> materialIndex;
    std::vector<std::string> materialNames;
    std::vector<std::optional<TextureSpec>> textureSpecs;
    if (top.has("materials")) {
        const Json& mats = top["materials"];
        std::string p = top.at("materials");
        if (!mats.is_object()) ctx.error(p, std::string("expected an object of named materials, got ") + typeName(mats));
        for (auto it = mats.begin(); it != mats.end(); ++it) {
            std::optional<TextureSpec> tex;
            if (it.key().empty()) ctx.error(jsonPointerChild(p, it.key()), "a material name must not be empty");
            if (it.key().size() > kMaxNameLength)
                ctx.error(p, "a material name of " + std::to_string(it.key().size()) + " characters, more than the limit of " +
                                 std::to_string(kMaxNameLength));
            scene.materials.push_back(parseMaterial(ctx, it.key(), it.value(), jsonPointerChild(p, it.key()), tex));
            materialIndex[it.key()] = int(scene.materials.size() - 1);
            materialNames.push_back(it.key());
            textureSpecs.push_back(std::move(tex));
        }
    }

    if (top.has("lights")) {
        const Json& lights = top["lights"];
        std::string p = top.at("lights");
        if (!lights.is_array()) ctx.error(p, std::string("expected an array of lights, got ") + typeName(lights));
        if (lights.size() > kMaxLights)
            ctx.error(p, std::to_string(lights.size()) + " lights, more than the limit of " + std::to_string(kMaxLights));
        for (size_t i = 0; i < lights.size(); ++i) scene.lights.push_back(parseLight(ctx, lights[i], jsonPointerChild(p, i)));
    }

    std::vector<ObjectSpec> specs;
    if (top.has("objects")) {
        const Json& objs = top["objects"];
        std::string p = top.at("objects");
        if (!objs.is_array()) ctx.error(p, std::string("expected an array of objects, got ") + typeName(objs));
        for (size_t i = 0; i < objs.size(); ++i)
            specs.push_back(parseObject(ctx, objs[i], jsonPointerChild(p, i), materialIndex, materialNames));
    }

    // Count before allocating: generated shapes from their formulas, texels from the checker
    // sizes (files are checked against their header by the texture reader).
    const size_t budget = availableMemoryBytes();
    size_t triangles = 0, texels = 0, textureTexels = 0;
    for (const auto& t : textureSpecs) {
        if (!t) continue;
        if (t->checker) {
            checkTextureMemory(ctx, t->path, "checker", t->resolution, t->minFilter, textureTexels);
        } else if (auto size = detail::textureFileSize(t->file);
                   size && size->x >= 1 && size->y >= 1 && size->x <= kMaxTextureSize && size->y <= kMaxTextureSize) {
            // (outside the size limit: the reader's own message, below)
            checkTextureMemory(ctx, jsonPointerChild(t->path, "file"), t->fileAsWritten, *size, t->minFilter, textureTexels);
        }
        if (t->checker) texels += texelCount(t->resolution.x, t->resolution.y, t->minFilter);
    }
    for (const ObjectSpec& s : specs) {
        triangles += s.triangles;
        checkMemory(ctx, s.path, triangles, texels, budget);
    }

    // Textures.
    for (size_t m = 0; m < textureSpecs.size(); ++m) {
        if (!textureSpecs[m]) continue;
        const TextureSpec& t = *textureSpecs[m];
        Texture tex;
        if (t.checker) {
            tex = makeChecker(t.squares, t.colorA, t.colorB, t.resolution);
        } else {
            try {
                tex = ctx.cache ? ctx.cache->texture(t.file, t.colorSpace) : loadTextureFile(t.file, t.colorSpace);
            } catch (const Error& e) {
                ctx.error(jsonPointerChild(t.path, "file"), e.what());
            }
            tex.name = t.fileAsWritten;
            scene.inputs.push_back(t.file);
            texels += texelCount(tex.width, tex.height, t.minFilter);
            checkMemory(ctx, jsonPointerChild(t.path, "file"), triangles, texels, budget);
        }
        tex.wrapS = t.wrapS;
        tex.wrapT = t.wrapT;
        tex.minFilter = t.minFilter;
        tex.magFilter = t.magFilter;
        tex.maxAnisotropy = t.maxAnisotropy;
        tex.borderColor = t.border;
        if (isMipmapped(tex.minFilter)) buildMipmaps(tex); // once, for both renderers
        scene.textures.push_back(std::move(tex));
        scene.materials[m].texture = int(scene.textures.size() - 1);
    }

    // Meshes, baked into world space.
    for (const ObjectSpec& s : specs) {
        Object obj;
        obj.shape = s.shape;
        obj.params = s.p;
        if (s.shape == Shape::Mesh) {
            obj.source = s.fileAsWritten;
            ObjLoadOptions opt;
            opt.normals = s.p.normals;
            opt.useMtl = s.material < 0;
            size_t perTriangle = kBytesPerTriangle;
            double free = double(budget) - double(triangles) * double(perTriangle) - double(texels) * 32.0;
            opt.maxTriangles = free > 0 ? size_t(free / double(perTriangle)) : 0;
            try {
                obj.mesh = mergeObj(scene, ctx.cache ? ctx.cache->obj(s.file, opt) : loadObj(s.file, opt),
                                    s.material >= 0 ? std::optional<int>(s.material) : std::nullopt);
            } catch (const Error& e) {
                ctx.error(jsonPointerChild(s.path, "file"), e.what());
            }
            triangles += obj.mesh.triangleCount();
            checkMemory(ctx, s.path, triangles, texels, budget);
        } else {
            obj.mesh = makeShape(s.shape, s.p);
            int material = s.material >= 0 ? s.material : defaultMaterialIndex(scene);
            obj.mesh.materials.assign(obj.mesh.triangleCount(), uint32_t(material));
            if (s.shape == Shape::Sphere) obj.sphere = AnalyticSphere{s.p.center, s.p.radius, s.worldFromObject};
            if (s.shape == Shape::Torus) obj.torus = AnalyticTorus{s.p.majorRadius, s.p.minorRadius, s.worldFromObject};
            if (s.shape == Shape::Cylinder)
                obj.cylinder = AnalyticCylinder{s.p.radius, s.p.height, s.p.caps, s.worldFromObject};
        }
        transformMesh(obj.mesh, s.worldFromObject);
        obj.worldFromObject = s.worldFromObject;
        // Wherever its numbers came from (sizes, scales, a matrix, an OBJ's vertices), the object
        // must lie inside the world both renderers handle.
        Bounds wb = meshBounds(obj.mesh);
        if (!wb.empty()) {
            double reach = 0;
            for (int k = 0; k < 3; ++k) reach = std::max({reach, std::fabs(double(wb.lo[k])), std::fabs(double(wb.hi[k]))});
            if (!(reach <= kMaxCoordinate))
                ctx.error(s.transformed ? s.path + "/transform" : s.path,
                          "the object reaches " + fmtNum(reach) + " in world space, outside the limit of +-" +
                              fmtNum(kMaxCoordinate) + " on each axis");
        }
        // The object's material when one serves all its triangles.
        const auto& mats = obj.mesh.materials;
        if (!mats.empty() && std::all_of(mats.begin(), mats.end(), [&](uint32_t m) { return m == mats[0]; }))
            obj.material = int(mats[0]);
        scene.objects.push_back(std::move(obj));
    }
    return scene;
}

} // namespace

Texture SceneFileCache::texture(const fs::path& file, std::optional<ColorSpace> colorSpace) {
    const auto key = std::make_pair(file, colorSpace ? int(*colorSpace) : -1);
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (auto it = textures_.find(key); it != textures_.end()) return it->second;
    }
    Texture t = loadTextureFile(file, colorSpace); // outside the lock: jobs read other files meanwhile
    std::lock_guard<std::mutex> lock(mutex_);
    ++reads_;
    return textures_.emplace(key, std::move(t)).first->second;
}

ObjData SceneFileCache::obj(const fs::path& file, const ObjLoadOptions& options) {
    const auto key = std::make_tuple(file, int(options.normals), options.useMtl);
    {
        std::lock_guard<std::mutex> lock(mutex_);
        // Over this load's triangle limit: read again, for the reader's own message.
        if (auto it = objs_.find(key); it != objs_.end() && it->second.mesh.triangleCount() <= options.maxTriangles)
            return it->second;
    }
    ObjData d = loadObj(file, options);
    std::lock_guard<std::mutex> lock(mutex_);
    ++reads_;
    return objs_.insert_or_assign(key, std::move(d)).first->second;
}

size_t SceneFileCache::reads() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return reads_;
}

Scene loadSceneFromText(std::string_view text, const fs::path& displayName, const fs::path& baseDir,
                        SceneFileCache* files) {
    Ctx ctx{displayName.string(), baseDir, files};
    Json root = parseText(text, ctx);
    Scene scene = buildScene(root, ctx);
    scene.file = displayName;
    scene.inputs.insert(scene.inputs.begin(), displayName);
    return scene;
}

Scene loadScene(const fs::path& file) {
    const std::string text = readInputFile(file, "scene file");
    fs::path base = file.parent_path();
    if (base.empty()) base = ".";
    return loadSceneFromText(text, file, base);
}

} // namespace core
