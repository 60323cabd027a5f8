#pragma once
// Parsing a JSON file other than a scene (bench suites, stored jobs, compare batches) with the
// scene files' nesting bound and a one-line message, and the words those messages use for a value.
#include <string>

#include <nlohmann/json.hpp>

namespace core {

// `text` parsed (comments allowed), nesting bounded by kMaxJsonDepth before the parser builds it;
// a syntax error or deeper nesting throws core::Error (exit 2) naming `name`.
nlohmann::json parseJsonText(const std::string& text, const std::string& name);

// What a value is, for "... must be a string, got an array": "null", "a boolean", "a number",
// "a string", "an array", "an object" (also the scene loader's words).
template <class Json> // nlohmann::json or nlohmann::ordered_json
const char* jsonTypeName(const Json& j) {
    using T = typename Json::value_t;
    switch (j.type()) {
    case T::null: return "null";
    case T::boolean: return "a boolean";
    case T::string: return "a string";
    case T::array: return "an array";
    case T::object: return "an object";
    case T::number_integer:
    case T::number_unsigned:
    case T::number_float: return "a number";
    case T::binary:
    case T::discarded: return "an unsupported value";
    }
    return "an unsupported value";
}

} // namespace core
