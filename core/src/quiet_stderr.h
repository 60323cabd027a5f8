#pragma once
// Keeps third-party libraries from printing on stderr while they run (core-internal).
//
// libpng's default error and warning handlers write "libpng error: ..." straight to stderr, and
// OpenImageIO 2.4's PNG reader installs no handler of its own, so a corrupt PNG would print that
// line before our one-line message (cli.md: one line per error). There is no API to silence it,
// so fd 2 is pointed at /dev/null for the duration of an image open or read and restored after.
// The same text reaches us through OIIO's geterror(), so nothing is lost. A process-wide mutex
// keeps two readers from interleaving their dup/dup2 pairs; other threads printing to stderr
// meanwhile (a progress bar) lose that output, which is why the scope is kept short.
#include <cstdio>
#include <mutex>

#include <fcntl.h>
#include <unistd.h>

namespace core::detail {

class QuietStderr {
  public:
    QuietStderr() : lock_(mutex()) {
        std::fflush(stderr);
        saved_ = ::fcntl(2, F_DUPFD_CLOEXEC, 0);
        int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
        if (null >= 0) ::close(null);
    }
    ~QuietStderr() {
        std::fflush(stderr);
        if (saved_ >= 0) {
            ::dup2(saved_, 2);
            ::close(saved_);
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

  private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    std::lock_guard<std::mutex> lock_;
    int saved_ = -1;
};

} // namespace core::detail
