// The strict JSON reader of scene files (json_reader.h).
#include "json_reader.h"

#include "core/json_text.h"

#include <cstdio>
#include <set>

namespace core::json_reader {

std::string fmtNum(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

std::string jsonPointerChild(const std::string& path, std::string_view key) {
    std::string out = path + "/";
    for (char c : key) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}
std::string jsonPointerChild(const std::string& path, size_t index) { return path + "/" + std::to_string(index); }

const char* typeName(const Json& j) { return core::jsonTypeName(j); }

std::string squote(std::string_view s) {
    std::string out(1, '\'');
    if (s.size() > 80) out.append(s.substr(0, 80)).append("...");
    else out.append(s);
    out.push_back('\'');
    return out;
}

std::string joinNames(const std::vector<std::string>& names) {
    const size_t shown = std::min<size_t>(names.size(), 20);
    std::string out;
    for (size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + names[i];
    if (shown < names.size()) out += ", ... (" + std::to_string(names.size() - shown) + " more)";
    return out;
}

namespace {

void lineColumn(std::string_view text, size_t byte, size_t& line, size_t& col) {
    line = 1;
    col = 1;
    for (size_t i = 0; i < byte && i < text.size(); ++i) {
        if (text[i] == '\n') {
            ++line;
            col = 1;
        } else {
            ++col;
        }
    }
}

} // namespace

Json parseText(std::string_view text, const Ctx& ctx) {
    // Duplicate keys: nlohmann keeps one silently; the callback sees every key with its object.
    struct Level { // one array or object being parsed
        bool isArray = false;
        std::string path;
        size_t index = 0;
        std::string key;
        std::set<std::string> keys;
    };
    std::vector<Level> stack;
    auto childPath = [&]() -> std::string {
        if (stack.empty()) return "";
        Level& f = stack.back();
        if (f.isArray) return jsonPointerChild(f.path, f.index++);
        return jsonPointerChild(f.path, f.key);
    };
    Json::parser_callback_t cb = [&](int depth, Json::parse_event_t event, Json& parsed) -> bool {
        switch (event) {
        case Json::parse_event_t::object_start:
        case Json::parse_event_t::array_start: {
            // Bounded before the level (and its pointer, as long as the depth) is made: 100,000
            // nested arrays would otherwise keep 100,000 growing pointers alive at once.
            if (depth >= kMaxJsonDepth)
                ctx.error(childPath(), "nested deeper than " + std::to_string(kMaxJsonDepth) +
                                           " arrays and objects (the limit; a scene needs 6)");
            Level f;
            f.isArray = event == Json::parse_event_t::array_start;
            f.path = childPath();
            stack.push_back(std::move(f));
            break;
        }
        case Json::parse_event_t::object_end:
        case Json::parse_event_t::array_end:
            if (!stack.empty()) stack.pop_back();
            break;
        case Json::parse_event_t::key: {
            Level& f = stack.back();
            f.key = parsed.get<std::string>();
            if (!f.keys.insert(f.key).second)
                ctx.error(jsonPointerChild(f.path, f.key), "duplicate key " + squote(f.key));
            break;
        }
        case Json::parse_event_t::value:
            if (!stack.empty() && stack.back().isArray) stack.back().index++;
            break;
        }
        return true;
    };
    try {
        return Json::parse(text.begin(), text.end(), cb, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    } catch (const Json::parse_error& e) {
        size_t line, col;
        lineColumn(text, e.byte > 0 ? e.byte - 1 : 0, line, col);
        std::string what = e.what();
        // "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error ..."
        size_t p = what.find(": ", what.find("parse error"));
        std::string detail = p == std::string::npos ? what : what.substr(p + 2);
        fail(ctx.file + ":" + std::to_string(line) + ":" + std::to_string(col) + ": invalid JSON: " + detail);
    } catch (const Json::exception& e) {
        // e.g. "[json.exception.out_of_range.406] number overflow parsing '1e999'": no position
        // from nlohmann, but the callback's stack knows where the number was going.
        std::string where;
        if (!stack.empty()) {
            const Level& f = stack.back();
            where = (f.isArray ? jsonPointerChild(f.path, f.index) : jsonPointerChild(f.path, f.key)) + ": ";
        }
        std::string what = e.what();
        size_t p = what.find("] ");
        fail(ctx.file + ": " + where + "invalid JSON: " + (p == std::string::npos ? what : what.substr(p + 2)) +
             " (numbers must be finite)");
    }
}

} // namespace core::json_reader
