#pragma once
// The strict JSON reader of scene files (internal to core): the text parsed with duplicate keys
// refused and syntax errors at line:column, and its values read with their JSON pointers, every
// wrong type, range or unknown key one message "FILE: /POINTER: WHAT" (core::Error, exit 2). The
// scene's own rules are core/src/scene.cpp's.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/scene.h" // the limits (kMaxCoordinate, kMaxColor, ...) and nearestKey

namespace core::json_reader {

using Json = nlohmann::ordered_json; // keeps the file's order for materials (and for `info`)

// A number as messages show it (%.9g).
std::string fmtNum(double v);
// The JSON pointer of a member (key escaped as RFC 6901 says) or of an array element.
std::string jsonPointerChild(const std::string& path, std::string_view key);
std::string jsonPointerChild(const std::string& path, size_t index);
// "a string", "an array", ...: what a value is, for "expected X, got Y".
const char* typeName(const Json& j);
// Quoted, and cut to 80 characters: a message quotes what the file says, within one line.
std::string squote(std::string_view s);
// At most 20 names: a message stays one readable line however many a scene defines.
std::string joinNames(const std::vector<std::string>& names);

// The file being read (its name in messages, the folder relative paths resolve in) and the readers
// of its values, each taking the value's JSON pointer for its message.
struct Ctx {
    std::string file; // as shown in messages
    std::filesystem::path baseDir; // relative paths resolve here
    SceneFileCache* cache = nullptr; // where the files it names are read from, when set

    [[noreturn]] void error(const std::string& path, const std::string& what) const {
        // A pointer holds the file's own keys, which may be of any length: cut, as squote cuts
        // quoted text, so the message stays one readable line.
        std::string where = path.empty() ? std::string("/") : path;
        if (where.size() > 160) where = where.substr(0, 80) + "..." + where.substr(where.size() - 60);
        fail(file + ": " + where + ": " + what);
    }

    // ---- scalars
    double number(const Json& j, const std::string& path) const {
        if (!j.is_number()) error(path, std::string("expected a number, got ") + typeName(j));
        double v = j.get<double>();
        if (!std::isfinite(v)) error(path, "the number must be finite");
        return v;
    }
    float toFloat(double v, const std::string& path) const {
        if (std::fabs(v) > double(FLT_MAX)) error(path, fmtNum(v) + " does not fit a 32-bit float");
        return float(v);
    }
    float real(const Json& j, const std::string& path) const { return toFloat(number(j, path), path); }
    int integer(const Json& j, const std::string& path, long lo, long hi) const {
        if (!j.is_number()) error(path, std::string("expected an integer, got ") + typeName(j));
        double v = j.get<double>();
        if (!std::isfinite(v) || v != std::floor(v)) error(path, "expected an integer, got " + fmtNum(v));
        if (v < double(lo) || v > double(hi))
            error(path, fmtNum(v) + " is out of range: allowed " + std::to_string(lo) + " .. " + std::to_string(hi));
        return int(v);
    }
    bool boolean(const Json& j, const std::string& path) const {
        if (!j.is_boolean()) error(path, std::string("expected true or false, got ") + typeName(j));
        return j.get<bool>();
    }
    std::string string(const Json& j, const std::string& path) const {
        if (!j.is_string()) error(path, std::string("expected a string, got ") + typeName(j));
        return j.get<std::string>();
    }
    std::string choice(const Json& j, const std::string& path, const std::vector<std::string>& allowed) const {
        std::string s = string(j, path);
        if (std::find(allowed.begin(), allowed.end(), s) != allowed.end()) return s;
        std::string msg = "unknown value " + squote(s) + " (allowed: " + joinNames(allowed) + ")";
        std::string near = nearestKey(s, allowed);
        if (!near.empty()) msg += "; did you mean " + squote(near) + "?";
        error(path, msg);
    }

    // ---- vectors
    const Json& array(const Json& j, const std::string& path, size_t n, const char* what) const {
        if (!j.is_array() || j.size() != n)
            error(path, std::string("expected ") + what + ", got " +
                            (j.is_array() ? "an array of " + std::to_string(j.size()) : std::string(typeName(j))));
        return j;
    }
    glm::vec3 vec3(const Json& j, const std::string& path) const {
        array(j, path, 3, "[x, y, z]");
        return {real(j[0], jsonPointerChild(path, 0)), real(j[1], jsonPointerChild(path, 1)),
                real(j[2], jsonPointerChild(path, 2))};
    }
    glm::vec2 vec2(const Json& j, const std::string& path) const {
        array(j, path, 2, "two numbers");
        return {real(j[0], jsonPointerChild(path, 0)), real(j[1], jsonPointerChild(path, 1))};
    }
    glm::vec3 color(const Json& j, const std::string& path) const {
        array(j, path, 3, "a colour [r, g, b]");
        glm::vec3 c;
        for (int k = 0; k < 3; ++k) {
            std::string p = jsonPointerChild(path, size_t(k));
            c[k] = real(j[size_t(k)], p);
            if (c[k] < 0) error(p, "colour components must be >= 0, got " + fmtNum(c[k]));
            if (c[k] > kMaxColor) error(p, fmtNum(c[k]) + " is over the limit of " + fmtNum(kMaxColor) + " for a colour");
        }
        return c;
    }
    // A point of the world (or of an object): every coordinate within kMaxCoordinate.
    glm::vec3 point(const Json& j, const std::string& path) const {
        glm::vec3 v = vec3(j, path);
        for (int k = 0; k < 3; ++k)
            if (std::fabs(v[k]) > kMaxCoordinate)
                error(jsonPointerChild(path, size_t(k)), fmtNum(v[k]) + " is out of range: coordinates within +-" +
                                                             fmtNum(kMaxCoordinate));
        return v;
    }
    // A direction: its length between kMinLength and kMaxCoordinate, so it normalizes in float.
    glm::vec3 direction(const Json& j, const std::string& path) const {
        glm::vec3 d = vec3(j, path);
        double len = glm::length(glm::dvec3(d));
        if (!(len > 0)) error(path, "a direction must not be zero");
        if (len < double(float(kMinLength)) || len > kMaxCoordinate)
            error(path, "a direction's length must be within " + fmtNum(kMinLength) + " .. " + fmtNum(kMaxCoordinate) +
                            ", got " + fmtNum(len));
        return d;
    }
    // A length (radius, size, near plane): kMinLength .. kMaxCoordinate.
    float length(const Json& j, const std::string& path) const {
        float v = real(j, path);
        if (!(v > 0)) error(path, "must be > 0, got " + fmtNum(v));
        if (v < float(kMinLength) || v > kMaxCoordinate)
            error(path, fmtNum(v) + " is out of range: lengths within " + fmtNum(kMinLength) + " .. " +
                            fmtNum(kMaxCoordinate));
        return v;
    }
    float nonNegative(const Json& j, const std::string& path, double hi) const {
        float v = real(j, path);
        if (!(v >= 0)) error(path, "must be >= 0, got " + fmtNum(v));
        if (v > hi) error(path, fmtNum(v) + " is out of range: allowed 0 .. " + fmtNum(hi));
        return v;
    }
};

// One JSON object of the file with its allowed keys checked on construction: an unknown key is an
// error naming it (and the nearest allowed one).
struct JsonObject {
    const Ctx& ctx;
    const Json& j;
    std::string path;

    JsonObject(const Ctx& c, const Json& json, std::string p, const std::vector<std::string>& allowed)
        : ctx(c), j(json), path(std::move(p)) {
        if (!j.is_object()) ctx.error(path, std::string("expected an object, got ") + typeName(j));
        for (auto it = j.begin(); it != j.end(); ++it) {
            if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
            std::string msg = "unknown key " + squote(it.key());
            std::string near = nearestKey(it.key(), allowed);
            if (!near.empty()) msg += "; did you mean " + squote(near) + "?";
            else msg += " (allowed: " + joinNames(allowed) + ")";
            ctx.error(at(it.key()), msg);
        }
    }
    bool has(const char* key) const { return j.contains(key); }
    const Json& operator[](const char* key) const { return j.at(key); }
    std::string at(std::string_view key) const { return jsonPointerChild(path, key); }
    const Json& require(const char* key) const {
        if (!j.contains(key)) ctx.error(path, std::string("missing key ") + squote(key));
        return j.at(key);
    }
};

// The file's text parsed: comments allowed, duplicate keys refused, nesting bounded by
// kMaxJsonDepth, syntax errors at line:column of ctx.file.
Json parseText(std::string_view text, const Ctx& ctx);

} // namespace core::json_reader
