#pragma once
// Each subcommand registers its options on the root app and returns how to run it once parsed.
// Argument parsing and dispatch only: the work lives in the libraries.
#include <functional>

#include <CLI/CLI.hpp>

namespace cli {

struct Command {
    CLI::App* app = nullptr;
    std::function<int()> run; // returns the exit code; throws core::Error on bad input
};

Command addInfoCommand(CLI::App& root);
Command addRayCommand(CLI::App& root);
Command addRasterCommand(CLI::App& root);
Command addViewCommand(CLI::App& root);
Command addCompareCommand(CLI::App& root);
Command addDiffCommand(CLI::App& root);
Command addBenchCommand(CLI::App& root);
Command addExportCommand(CLI::App& root);

} // namespace cli
