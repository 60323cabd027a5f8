#pragma once
// Keeps third-party libraries from printing on stderr while they run (core-internal).
//
// libpng's default error and warning handlers write "libpng error: ..." straight to stderr, and
// OpenImageIO 2.4's PNG reader installs no handler of its own, so a corrupt PNG would print that
// line before our one-line message (cli.md: one line per error). There is no API to silence it,
// so fd 2 is pointed at /dev/null for the duration of an image open or read and restored after.
// The same text reaches us through OIIO's geterror(), so nothing is lost. The redirection is
// counted: the first reader to enter points fd 2 at /dev/null and the last one to leave restores
// it, so two images can still be read in parallel (compare reads both files at once). Other
// threads printing to stderr meanwhile (a progress bar) lose that output, which is why the scope
// is kept to the open and the read. Fuzzing builds (SHADEDIFF_KEEP_STDERR) keep stderr as it is:
// there it carries the fuzzer's and the sanitizers' reports, which must never go to /dev/null.
#include <cstdio>
#include <mutex>

#include <fcntl.h>
#include <unistd.h>

namespace core::detail {

#ifdef SHADEDIFF_KEEP_STDERR
class QuietStderr {
  public:
    QuietStderr() {} // user-provided: a scope object, never "unused"
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;
};
#else
class QuietStderr {
  public:
    QuietStderr() {
        std::lock_guard<std::mutex> lock(state().mutex);
        State& st = state();
        if (st.depth++ > 0) return;
        std::fflush(stderr);
        st.saved = ::fcntl(2, F_DUPFD_CLOEXEC, 0);
        int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
        if (st.saved >= 0 && null >= 0) ::dup2(null, 2);
        if (null >= 0) ::close(null);
    }
    ~QuietStderr() {
        std::lock_guard<std::mutex> lock(state().mutex);
        State& st = state();
        if (--st.depth > 0) return;
        std::fflush(stderr);
        if (st.saved >= 0) {
            ::dup2(st.saved, 2);
            ::close(st.saved);
            st.saved = -1;
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

  private:
    struct State {
        std::mutex mutex;
        int depth = 0;   // readers inside a quiet scope
        int saved = -1;  // the real stderr while depth > 0
    };
    static State& state() {
        static State s;
        return s;
    }
};
#endif

} // namespace core::detail
