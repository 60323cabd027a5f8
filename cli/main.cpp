// shadediff: one program, subcommands. Only this file catches errors: it prints one line,
// "shadediff: error: ...", and returns the documented exit code (docs/cli.md).
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/error.h"
#include "core/input_file.h"

namespace {

// What a command printed must have reached stdout: a full disk or /dev/full behind it is exit 3
// (one line), never a silent 0 with the output lost. Called after every path that prints.
int checkStdout(int code) {
    errno = 0;
    const bool ok = std::fflush(stdout) == 0 && !std::ferror(stdout);
    // A command that failed has printed its one line already; that error stands.
    if (ok || (code != core::kExitOk && code != core::kExitFail)) return code;
    const int err = errno;
    std::fprintf(stderr, "shadediff: error: cannot write to standard output: %s\n",
                 err ? std::strerror(err) : "write error");
    return core::kExitEnvironment;
}

int run(int argc, char** argv);

} // namespace

int main(int argc, char** argv) { return checkStdout(run(argc, argv)); }

namespace {

int run(int argc, char** argv) {
    core::rememberInputs(); // no output of this process may replace a file it read (docs/hardening.md)
    // A file-size limit (a full disk for this process) is a failed write reported as exit 3, on
    // stdout too, never a silent kill by SIGXFSZ.
    std::signal(SIGXFSZ, SIG_IGN);
    CLI::App app{"shadediff: a reference ray caster, an OpenGL rasterizer and a comparator for local "
                 "illumination (flat, Gouraud, Phong)",
                 "shadediff"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "shadediff 0.1.0");
    std::vector<cli::Command> commands = {
        cli::addInfoCommand(app),    cli::addRayCommand(app),  cli::addRasterCommand(app),
        cli::addViewCommand(app),    cli::addCompareCommand(app), cli::addDiffCommand(app),
        cli::addBenchCommand(app),   cli::addExportCommand(app),
    };
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // CLI11 reports a mistyped command as "A subcommand is required", which hides the word.
        if (argc > 1 && argv[1][0] != '-') {
            std::string names;
            bool known = false;
            for (const auto& c : commands) {
                if (!c.app) continue;
                known = known || c.app->get_name() == argv[1];
                names += (names.empty() ? "" : ", ") + c.app->get_name();
            }
            if (!known) {
                std::fprintf(stderr, "shadediff: error: unknown command '%s' (commands: %s)\n", argv[1],
                             names.c_str());
                return core::kExitBadInput;
            }
        }
        std::fprintf(stderr, "shadediff: error: %s (see 'shadediff --help')\n", e.what());
        return core::kExitBadInput;
    }
    try {
        for (auto& c : commands)
            if (c.app && c.app->parsed()) return c.run();
    } catch (const core::Error& e) {
        std::fprintf(stderr, "shadediff: error: %s\n", e.what());
        return e.exitCode();
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "shadediff: error: out of memory\n");
        return core::kExitEnvironment;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "shadediff: error: %s\n", e.what());
        return core::kExitBadInput;
    }
    return core::kExitBadInput;
}

} // namespace
