// Child processes for the tests that run the real executable: start one with its output sent to a
// log file, variables added to its environment and resource limits set, then wait for it or poll it.
// Everything the child needs (argv, envp, the log path) is built before fork(): between fork() and
// exec the child only makes async-signal-safe calls, so a test may start a process while threads of
// its own are running (a thread holding the allocator's lock at fork() cannot deadlock the child).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace testproc {

// Which of the child's standard streams go to Options::log.
enum class Redirect {
    StdoutAndStderr, // both to the log, in the order written
    StderrOnly,      // stderr to the log, stdout inherited from the test
};

// A resource limit set (soft and hard) in the child before exec, e.g. {RLIMIT_FSIZE, 64 * 1024}.
struct Limit {
    int resource = 0;
    rlim_t value = RLIM_INFINITY;
};

struct Options {
    std::vector<std::string> args; // args[0] is the path of the executable (run as is, no PATH lookup)
    std::string log;               // created or truncated (0644); empty: the streams are inherited
    Redirect redirect = Redirect::StdoutAndStderr;
    // Set in order, each replacing a variable of that name (as setenv(name, value, 1) does).
    std::vector<std::pair<std::string, std::string>> env;
    std::vector<int> ignoredSignals; // set to SIG_IGN before exec (kept across it), e.g. SIGXFSZ
    std::vector<Limit> limits;       // setrlimit, after the signals above
};

// Starts the child; returns its pid. Throws std::system_error when fork() fails (so that no caller
// ever holds -1, which kill() would read as "every process").
inline pid_t start(const Options& o) {
    // argv: pointers into a copy of the arguments (execve takes char* const*).
    std::vector<std::string> args = o.args;
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);

    // envp: this process's environment with o.env applied the way setenv(name, value, 1) would.
    std::vector<std::string> added;
    added.reserve(o.env.size());
    std::vector<char*> envp;
    for (char** e = environ; e && *e; ++e) envp.push_back(*e);
    for (const auto& [name, value] : o.env) {
        added.push_back(name + "=" + value);
        char* entry = added.back().data();
        bool replaced = false;
        for (char*& e : envp) {
            if (std::strncmp(e, name.c_str(), name.size()) == 0 && e[name.size()] == '=') {
                e = entry;
                replaced = true;
                break;
            }
        }
        if (!replaced) envp.push_back(entry);
    }
    envp.push_back(nullptr);

    const char* log = o.log.empty() ? nullptr : o.log.c_str();
    const bool toStdout = o.redirect == Redirect::StdoutAndStderr;

    pid_t pid = fork();
    if (pid < 0) throw std::system_error(errno, std::generic_category(), "fork");
    if (pid == 0) {
        // The child: async-signal-safe calls only, no allocation.
        if (log) {
            int fd = ::open(log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (fd >= 0) {
                if (toStdout) dup2(fd, 1);
                dup2(fd, 2);
                if (fd > 2) close(fd);
            }
        }
        for (int sig : o.ignoredSignals) signal(sig, SIG_IGN);
        for (const Limit& l : o.limits) {
            rlimit r{l.value, l.value};
            setrlimit(l.resource, &r);
        }
        execve(argv[0], argv.data(), envp.data());
        _exit(127);
    }
    return pid;
}

// Waits for the child to end and reaps it; returns its waitpid status (WIFEXITED, WTERMSIG, ...).
inline int wait(pid_t pid) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) throw std::system_error(errno, std::generic_category(), "waitpid");
    }
    return status;
}

// Without blocking: the child's waitpid status when it has ended (and is now reaped), nothing while
// it runs.
inline std::optional<int> poll(pid_t pid) {
    int status = 0;
    pid_t r = waitpid(pid, &status, WNOHANG);
    if (r < 0) throw std::system_error(errno, std::generic_category(), "waitpid");
    if (r == 0) return std::nullopt;
    return status;
}

// A waitpid status as one number: the exit code, or 128 + the signal for a killed child (as a shell says).
inline int exitCode(int status) {
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

} // namespace testproc
