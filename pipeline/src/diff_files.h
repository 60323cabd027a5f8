#pragma once
// What the diff job and its report agree on: the report's file names and the output folder check.
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/diff.h"

namespace pipeline {

// "TEST-vs-AGAINST": the base name of one comparison's maps.
std::string entryBase(const DiffEntry& e);

// Before rendering, nothing created: an existing file is a mistake on the command line (exit 2),
// a folder that cannot be made or written an environment problem (exit 3).
void checkWritableFolder(const std::filesystem::path& dir);

// Every file a report with these renders and comparisons ("test-vs-against") may hold.
std::vector<std::filesystem::path> reportFiles(const std::filesystem::path& dir, const std::vector<std::string>& renders,
                                               const std::vector<std::string>& comparisons);

} // namespace pipeline
