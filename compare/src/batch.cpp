// Batch files of `compare --batch`: read, checked entry by entry, paths resolved.
#include "cmp/batch.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/json_text.h"
#include "core/image_metadata.h"
#include "core/input_file.h"
#include "core/scene.h" // kMaxJsonDepth

namespace cmp {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;


} // namespace

std::vector<BatchEntry> readBatch(const fs::path& file) {
    const std::string name = file.string();
    const std::string text = core::readInputFile(file, "batch file");
    json root = core::parseJsonText(text, name);
    if (root.is_object() && root.size() == 1 && root.contains("comparisons")) root = root["comparisons"];
    if (!root.is_array())
        core::fail(name + ": a batch file is an array of comparisons (or {\"comparisons\": [...]}), got " + core::jsonTypeName(root));
    if (root.empty()) core::fail(name + ": the batch holds no comparison");
    const fs::path base = file.parent_path();
    std::vector<BatchEntry> entries;
    for (size_t i = 0; i < root.size(); ++i) {
        const json& j = root[i];
        std::string label = "entry " + std::to_string(i + 1);
        auto bad = [&](const std::string& why) { core::fail(name + ": " + label + ": " + why); };
        if (!j.is_object()) bad(std::string("expected an object, got ") + core::jsonTypeName(j));
        if (j.contains("name") && j["name"].is_string()) label += " ('" + core::printableName(j["name"].get<std::string>()) + "')";
        static const std::vector<std::string> keys = {"name", "reference", "test", "fail_on", "warn_on",
                                                      "mask", "layer", "object", "mask_image"};
        for (const auto& [key, value] : j.items())
            if (std::find(keys.begin(), keys.end(), key) == keys.end())
                bad("unknown key '" + key + "' (keys: name, reference, test, fail_on, warn_on, mask, layer, object, mask_image)");
        auto str = [&](const char* key, bool required) -> std::optional<std::string> {
            if (!j.contains(key)) {
                if (required) bad(std::string("missing key '") + key + "'");
                return std::nullopt;
            }
            if (!j[key].is_string() || j[key].get<std::string>().empty())
                bad(std::string("'") + key + "' must be a non-empty string, got " + core::jsonTypeName(j[key]));
            return j[key].get<std::string>();
        };
        BatchEntry e;
        e.name = *str("name", true);
        for (const BatchEntry& other : entries)
            if (other.name == e.name) bad("the name '" + core::printableName(e.name) + "' is used twice");
        e.reference = base / *str("reference", true);
        e.test = base / *str("test", true);
        for (const char* key : {"fail_on", "warn_on"}) {
            if (!j.contains(key)) continue;
            const json& list = j[key].is_string() ? json::array({j[key]}) : j[key];
            if (!list.is_array()) bad(std::string("'") + key + "' must be an array of conditions, got " + core::jsonTypeName(j[key]));
            for (const json& c : list) {
                if (!c.is_string()) bad(std::string("'") + key + "' holds " + core::jsonTypeName(c) + ", not a condition string");
                try {
                    e.conditions.push_back(parseCondition(c.get<std::string>(), key[0] == 'f', key));
                } catch (const core::Error& err) {
                    bad(err.what());
                }
                if (!e.conditions.back().scope.empty())
                    bad(std::string(key) + " '" + c.get<std::string>() + "': a 'NAME:' scope has no meaning in a batch entry");
            }
        }
        e.mask = str("mask", false);
        if (e.mask) try {
                parseMaskMode(*e.mask);
            } catch (const core::Error& err) {
                bad(err.what());
            }
        e.layer = str("layer", false);
        if (j.contains("object")) {
            const json& o = j["object"];
            auto item = [&](const json& v) {
                if (!(v.is_string() || v.is_number_unsigned()))
                    bad("'object' lists " + std::string(core::jsonTypeName(v)) + ": give ids or names");
                if (v.is_string() && v.get<std::string>().find_first_not_of(" \t") == std::string::npos)
                    bad("'object' lists an empty name");
                return v.is_string() ? v.get<std::string>() : std::to_string(v.get<uint64_t>());
            };
            // A string is --object's comma-separated list; an array's items are taken whole.
            if (o.is_number_unsigned()) e.object = std::vector<std::string>{item(o)};
            else if (o.is_string()) {
                std::vector<std::string> items;
                const std::string list = item(o);
                for (size_t start = 0;;) {
                    size_t end = list.find(',', start);
                    items.push_back(list.substr(start, end == std::string::npos ? std::string::npos : end - start));
                    if (end == std::string::npos) break;
                    start = end + 1;
                }
                e.object = items;
            } else if (o.is_array() && !o.empty()) {
                std::vector<std::string> items;
                for (const json& v : o) items.push_back(item(v));
                e.object = items;
            } else bad(std::string("'object' must be an id, a name or a list of them, got ") + core::jsonTypeName(o));
        }
        if (auto m = str("mask_image", false)) e.maskImage = base / *m;
        entries.push_back(std::move(e));
    }
    return entries;
}

} // namespace cmp
