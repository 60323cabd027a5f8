// Parsing JSON files other than scenes (core/json_text.h).
#include "core/json_text.h"

#include "core/error.h"
#include "core/scene.h"

namespace core {

nlohmann::json parseJsonText(const std::string& text, const std::string& name) {
    using json = nlohmann::json;
    json::parser_callback_t depthLimit = [&name](int depth, json::parse_event_t event, json&) {
        if ((event == json::parse_event_t::object_start || event == json::parse_event_t::array_start) &&
            depth >= kMaxJsonDepth)
            fail(name + ": nested deeper than " + std::to_string(kMaxJsonDepth) + " arrays and objects (the limit)");
        return true;
    };
    try {
        return json::parse(text, depthLimit, true, /*ignore_comments=*/true);
    } catch (const json::parse_error& e) {
        // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line 3, ..."
        std::string what = e.what();
        auto pos = what.find("] ");
        fail(name + ": invalid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    }
}

} // namespace core
