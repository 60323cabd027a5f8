#pragma once
// Errors that reach the user. Only main() catches them; it prints "shadediff: error: <what>" and
// returns exitCode. Messages name the file, the place (JSON path, line) and what is allowed.
#include <stdexcept>
#include <string>

namespace core {

// The documented exit codes of every subcommand (docs/cli.md).
enum ExitCode : int {
    kExitOk = 0,          // success
    kExitFail = 1,        // a comparison over its --fail threshold
    kExitBadInput = 2,    // bad input or usage
    kExitEnvironment = 3, // no GL context, output folder not writable, ...
};

class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& what, int exitCode = kExitBadInput)
        : std::runtime_error(what), exitCode_(exitCode) {}
    int exitCode() const { return exitCode_; }

  private:
    int exitCode_;
};

// Bad input: exit 2.
[[noreturn]] inline void fail(const std::string& what) { throw Error(what, kExitBadInput); }
// Environment problem: exit 3.
[[noreturn]] inline void failEnvironment(const std::string& what) { throw Error(what, kExitEnvironment); }

// Internal invariant, kept in release builds. A failure is a bug in shadediff, not bad input.
[[noreturn]] void checkFailed(const char* expr, const char* file, int line);
#define SD_CHECK(expr) ((expr) ? (void)0 : ::core::checkFailed(#expr, __FILE__, __LINE__))

} // namespace core
