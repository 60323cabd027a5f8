#pragma once
// `compare --batch FILE.json`: many comparisons described in one file, each with its own conditions
// and options (docs/cli.md, "Batch").
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cmp/condition.h"

namespace cmp {

struct BatchEntry {
    std::string name;                        // unique within the file
    std::filesystem::path reference, test;   // resolved against the batch file's folder
    std::vector<Condition> conditions;       // fail_on, then warn_on
    std::optional<std::string> mask, layer;  // as the options --mask, --layer
    std::optional<std::vector<std::string>> object; // --object's items, not joined (a name may hold a comma)
    std::optional<std::filesystem::path> maskImage; // resolved as the images
};

// Reads a batch file: a JSON array (or {"comparisons": [...]}) of objects with the keys name,
// reference, test (required), fail_on, warn_on (arrays of condition strings), mask, layer, object
// (string; a number or an array of ids/names is accepted too) and mask_image. Throws core::Error
// (exit 2) as one line "FILE: entry N ('NAME'): problem" for an unknown key, a wrong type, a
// missing or repeated name, a bad condition or mask, or "FILE: problem" when it is no such array.
std::vector<BatchEntry> readBatch(const std::filesystem::path& file);

} // namespace cmp
