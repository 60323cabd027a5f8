#pragma once
// Parsing a JSON file other than a scene (bench suites, stored jobs, compare batches) with the
// scene files' nesting bound and a one-line message.
#include <string>

#include <nlohmann/json.hpp>

namespace core {

// `text` parsed (comments allowed), nesting bounded by kMaxJsonDepth before the parser builds it;
// a syntax error or deeper nesting throws core::Error (exit 2) naming `name`.
nlohmann::json parseJsonText(const std::string& text, const std::string& name);

} // namespace core
