// Writing outputs: temporaries, atomic renames, transactions, clean-up on signals, and the rule
// that no output replaces an input (core/output_file.h).
#include "core/output_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "core/input_file.h"

namespace core {

namespace fs = std::filesystem;

namespace {

// ---- temporaries removed on a signal ----------------------------------------------------------
// A fixed table, so that the handler touches no allocator: a slot is claimed (0 -> 1), its path
// written, then published (1 -> 2 for a file, 3 for a folder, 4 for a staging folder, removed with
// all it holds: its files take no slots, so a folder of any number of files fits the table); the
// handler acts on published slots.
constexpr int kSlots = 512;
struct Slot {
    std::atomic<int> state{0};
    char path[PATH_MAX]{}; // initialized: the table is constant-initialized (no start-up pass over its 2 MiB)
};
Slot gSlots[kSlots];

// Set while OutputTransaction::commit renames: a signal then waits for the last rename.
std::atomic<bool> gCommitting{false};
std::atomic<int> gPendingSignal{0};
const int kCleanSignals[] = {SIGINT, SIGTERM, SIGHUP};

// Empties the folder open as `dir` (async-signal-safe: getdents64, unlinkat, openat, no allocator),
// following no link: a link is removed, never what it points at. `depth` bounds the recursion.
void emptyFolder(int dir, int depth) {
    alignas(8) char buffer[2048];
    for (int pass = 0; pass < 4; ++pass) { // again from the start: removals may shift the listing
        bool removed = false;
        ::lseek(dir, 0, SEEK_SET);
        for (long n; (n = ::syscall(SYS_getdents64, dir, buffer, sizeof buffer)) > 0;) {
            for (long at = 0; at < n;) {
                struct Entry {
                    ino64_t ino;
                    off64_t off;
                    unsigned short reclen;
                    unsigned char type;
                    char name[1];
                };
                const Entry* e = reinterpret_cast<const Entry*>(buffer + at);
                at += e->reclen;
                const char* name = e->name;
                if (name[0] == '.' && (name[1] == 0 || (name[1] == '.' && name[2] == 0))) continue;
                bool folder = e->type == DT_DIR;
                if (e->type == DT_UNKNOWN) {
                    struct stat st {};
                    folder = ::fstatat(dir, name, &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISDIR(st.st_mode);
                }
                if (folder && depth > 0) {
                    const int sub = ::openat(dir, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
                    if (sub >= 0) {
                        emptyFolder(sub, depth - 1);
                        ::close(sub);
                    }
                }
                if (::unlinkat(dir, name, folder ? AT_REMOVEDIR : 0) == 0) removed = true;
            }
        }
        if (!removed) return;
    }
}

void removeTemporaries() {
    for (Slot& s : gSlots)
        if (s.state.load() == 2) ::unlink(s.path);
    for (Slot& s : gSlots) {
        if (s.state.load() != 4) continue;
        const int dir = ::open(s.path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
        if (dir < 0) continue;
        emptyFolder(dir, 16);
        ::close(dir);
        ::rmdir(s.path);
    }
    for (int pass = 0; pass < 4; ++pass) // nested folders: the innermost goes first
        for (Slot& s : gSlots)
            if (s.state.load() == 3) ::rmdir(s.path);
}

void dieBy(int sig) {
    removeTemporaries();
    ::signal(sig, SIG_DFL);
    ::raise(sig); // blocked while the handler runs: delivered, with the default action, on return
}

extern "C" void onSignal(int sig) {
    const int saved = errno;
    if (gCommitting.load()) {
        gPendingSignal.store(sig);
    } else {
        dieBy(sig);
    }
    errno = saved;
}

void installHandlers() {
    static std::once_flag once;
    std::call_once(once, [] {
        for (int sig : kCleanSignals) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue; // nohup keeps it
            struct sigaction sa {};
            sa.sa_handler = onSignal;
            sigemptyset(&sa.sa_mask);
            for (int other : kCleanSignals) sigaddset(&sa.sa_mask, other);
            sa.sa_flags = SA_RESTART;
            ::sigaction(sig, &sa, nullptr);
        }
        ::signal(SIGXFSZ, SIG_IGN); // write(2) then fails with EFBIG: reported, temporaries removed
    });
}

std::atomic<unsigned> gTempCounter{0};

std::string temporaryName(const fs::path& file) {
    std::string name(1, '.');
    name += file.filename().string();
    name += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(gTempCounter++);
    name += file.extension().string();
    return name;
}

thread_local OutputTransaction* tCurrent = nullptr;

// "a FIFO", "a character device", ...: what is at an output path that is not a file.
std::string specialKind(mode_t mode) {
    if (S_ISFIFO(mode)) return "FIFO (named pipe)";
    if (S_ISCHR(mode)) return "character device";
    if (S_ISBLK(mode)) return "block device";
    if (S_ISSOCK(mode)) return "socket";
    return "special file";
}

bool sameIdentity(const struct stat& a, const struct stat& b) { return a.st_dev == b.st_dev && a.st_ino == b.st_ino; }

void checkFolderWritable(const fs::path& folder) {
    std::error_code ec;
    if (!fs::exists(folder, ec)) failEnvironment(folder.string() + ": output folder does not exist");
    if (!fs::is_directory(folder, ec)) failEnvironment(folder.string() + ": output folder is not a folder");
    if (::access(folder.c_str(), W_OK | X_OK) != 0) failEnvironment(folder.string() + ": output folder is not writable");
}

} // namespace

namespace {

// Claims a slot for `path` published as `state` (2 file, 3 folder, 4 staging folder); -1 when full.
int remember(const fs::path& path, int state) {
    installHandlers();
    const std::string& p = path.native();
    if (p.size() >= PATH_MAX) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int expected = 0;
        if (!gSlots[i].state.compare_exchange_strong(expected, 1)) continue;
        std::memcpy(gSlots[i].path, p.c_str(), p.size() + 1);
        gSlots[i].state.store(state);
        return i;
    }
    return -1;
}

// ---- staging folders left by a process that is gone (SIGKILL) ----------------------------------
// A staging folder holds kStagingMark, naming the process that made it: host, boot, PID namespace,
// PID and the PID's start time. A later transaction on the same folder removes a sibling staging
// folder only when that process provably no longer runs: the same host, boot and PID namespace,
// and that PID gone or started at another time. Anything else is left alone: another boot id may
// be another machine of the same name on a shared file system, not a reboot.
constexpr const char* kStagingMark = ".shadediff-staging";

std::string firstLine(const char* file) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
}

// Field 22 of /proc/PID/stat: the process's start time in clock ticks after boot ("" when gone).
std::string startTime(const std::string& pid) {
    const std::string text = firstLine(("/proc/" + pid + "/stat").c_str());
    const size_t close = text.rfind(')');
    if (close == std::string::npos) return {};
    std::istringstream rest(text.substr(close + 2));
    std::string field;
    for (int i = 3; i <= 22 && rest >> field; ++i)
        if (i == 22) return field;
    return {};
}

// host, boot, pid namespace, pid, start time; a field unknown is "" (and then nothing is provable).
std::vector<std::string> processMark(const std::string& pid) {
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) != 0) host[0] = 0;
    char ns[64] = {};
    if (::readlink("/proc/self/ns/pid", ns, sizeof ns - 1) < 0) ns[0] = 0;
    return {host, firstLine("/proc/sys/kernel/random/boot_id"), ns, pid, startTime(pid)};
}

bool abandoned(const fs::path& staging, const std::string& pid) {
    struct stat st {};
    if (::lstat(staging.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid()) return false;
    const fs::path mark = staging / kStagingMark;
    if (::lstat(mark.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size > 4096) return false;
    std::ifstream in(mark);
    std::vector<std::string> theirs;
    for (std::string line; std::getline(in, line);) theirs.push_back(line);
    if (theirs.size() != 5 || theirs[3] != pid) return false; // the PID its name carries
    const std::vector<std::string> ours = processMark(theirs[3]);
    const std::string& host = ours[0];
    if (host.empty() || ours[1].empty() || theirs[0] != host || theirs[1] != ours[1]) return false;
    if (ours[2].empty() || theirs[2] != ours[2] || theirs[4].empty()) return false;
    return ours[4] != theirs[4]; // the PID gone ("") or now another process
}

// Whether `folder` holds (at any depth, following no link) a file this process read as an input.
bool holdsAnInput(const fs::path& folder) {
    std::error_code ec;
    for (fs::recursive_directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
        struct stat st {};
        if (::lstat(it->path().c_str(), &st) == 0 && !inputWithIdentity(st.st_dev, st.st_ino).empty()) return true;
    }
    return ec.operator bool(); // a folder that cannot be walked whole is kept
}

// Removes the abandoned staging folders of `folder`: named as temporaryName names them beside it,
// .NAME.tmp-PID-N followed by NAME's extension, and holding no input of this command (a leftover
// may be what the user passed to recover from it).
void removeAbandonedStaging(const fs::path& folder) {
    std::string prefix(1, '.'); // built by += : GCC 12 warns falsely (-Wrestrict) about "." + string
    prefix += folder.filename().string();
    prefix += ".tmp-";
    const std::string extension = folder.extension().string();
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(folder.parent_path(), ec)) {
        const std::string name = e.path().filename().string();
        if (name.size() <= prefix.size() + extension.size() || name.rfind(prefix, 0) != 0 ||
            name.compare(name.size() - extension.size(), extension.size(), extension) != 0)
            continue;
        const std::string rest = name.substr(prefix.size(), name.size() - prefix.size() - extension.size());
        const size_t dash = rest.find('-');
        if (dash == 0 || dash == std::string::npos || dash + 1 == rest.size() ||
            rest.find_first_not_of("0123456789-") != std::string::npos || rest.find('-', dash + 1) != std::string::npos)
            continue;
        if (!abandoned(e.path(), rest.substr(0, dash)) || holdsAnInput(e.path())) continue;
        std::error_code rm;
        fs::remove_all(e.path(), rm); // removes links inside, never what they point at
        if (!rm)
            std::fprintf(stderr, "shadediff: removed %s, the staging folder of an interrupted run (process %s)\n",
                         e.path().string().c_str(), rest.substr(0, dash).c_str());
    }
}

} // namespace

int rememberTemporary(const fs::path& path, bool folder) { return remember(path, folder ? 3 : 2); }

void forgetTemporary(int slot) {
    if (slot >= 0 && slot < kSlots) gSlots[slot].state.store(0);
}

void removeRememberedTemporaries() { removeTemporaries(); }

void writeAllBytes(int fd, const void* data, size_t size, const fs::path& target) {
    const char* bytes = static_cast<const char*>(data);
    size_t done = 0;
    while (done < size) {
        ssize_t n = ::write(fd, bytes + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0)
            failEnvironment(target.string() + ": cannot write: " + (n < 0 ? std::strerror(errno) : "no progress writing"));
        done += size_t(n);
    }
    if (::fsync(fd) != 0 && errno != EINVAL && errno != EROFS)
        failEnvironment(target.string() + ": cannot write: " + std::strerror(errno));
}

void checkNotOverwritingInput(const fs::path& output, const std::vector<fs::path>& inputs) {
    // By identity: the output itself (a hard link to an input is the input) and what it links to.
    struct stat outLink {}, outFile {};
    const bool hasLink = ::lstat(output.c_str(), &outLink) == 0;
    const bool hasFile = ::stat(output.c_str(), &outFile) == 0;
    // The rename replaces a regular file or a link; a device, FIFO or socket there (or a link to
    // one: /dev/stdout is a link to the terminal) would be renamed away, so it is refused.
    if (hasLink && !S_ISREG(outLink.st_mode) && !S_ISLNK(outLink.st_mode) && !S_ISDIR(outLink.st_mode))
        fail(output.string() + ": is an existing " + specialKind(outLink.st_mode) +
             "; outputs replace only a regular file or a link (not replaced)");
    if (hasLink && S_ISLNK(outLink.st_mode) && hasFile && !S_ISREG(outFile.st_mode) && !S_ISDIR(outFile.st_mode))
        fail(output.string() + ": is a link to a " + specialKind(outFile.st_mode) +
             "; outputs replace only a regular file or a link to one (not replaced)");
    for (const struct stat* st : {hasLink ? &outLink : nullptr, hasFile ? &outFile : nullptr}) {
        if (!st) continue;
        std::string in = inputWithIdentity(st->st_dev, st->st_ino);
        if (!in.empty()) fail(output.string() + ": output would overwrite the input " + in);
        for (const fs::path& p : inputs) {
            struct stat inSt {};
            if (::stat(p.c_str(), &inSt) == 0 && sameIdentity(*st, inSt))
                fail(output.string() + ": output would overwrite the input " + p.string());
        }
    }
    if (!hasLink) { // not there yet: the same path as an input not there yet either
        std::error_code ec;
        const fs::path o = fs::absolute(output, ec).lexically_normal();
        for (const fs::path& p : inputs)
            if (o == fs::absolute(p, ec).lexically_normal())
                fail(output.string() + ": output would overwrite the input " + p.string());
    }
}

void checkOutputs(const std::vector<fs::path>& outputs, const std::vector<fs::path>& inputs) {
    std::vector<std::pair<fs::path, fs::path>> seen; // (absolute path, as given)
    for (const fs::path& out : outputs) {
        std::error_code ec;
        const fs::path abs = fs::absolute(out, ec).lexically_normal();
        for (const auto& [other, given] : seen) {
            if (abs == other || fs::equivalent(abs, other, ec))
                fail(out.string() + ": given as two outputs (also as " + given.string() + ")");
        }
        seen.emplace_back(abs, out);
        if (fs::is_directory(out, ec)) fail(out.string() + ": output is an existing folder");
        checkNotOverwritingInput(out, inputs);
        fs::path folder = out.parent_path();
        checkFolderWritable(folder.empty() ? fs::path(".") : folder);
    }
}

void checkOutputFolder(const fs::path& folder) {
    std::error_code ec;
    const auto st = fs::status(folder, ec);
    if (fs::exists(st)) {
        if (!fs::is_directory(st)) fail(folder.string() + ": names an existing file, not a folder");
        checkFolderWritable(folder);
        return;
    }
    fs::path p = fs::absolute(folder, ec).lexically_normal();
    if (p.filename().empty()) p = p.parent_path();
    do {
        p = p.parent_path();
    } while (!p.empty() && p != p.parent_path() && !fs::exists(p, ec));
    if (!fs::is_directory(p, ec)) failEnvironment(folder.string() + ": cannot create the folder: " + p.string() + " is not a folder");
    if (::access(p.c_str(), W_OK | X_OK) != 0)
        failEnvironment(folder.string() + ": cannot create the folder: " + p.string() + " is not writable");
}

void writeAtomically(const fs::path& file, const std::function<void(const fs::path& tmp)>& write) {
    OutputTransaction* tx = OutputTransaction::current();
    fs::path tmp = tx ? tx->stagedPath(file) : fs::path();
    const bool staged = !tmp.empty();
    if (!staged) {
        fs::path folder = file.parent_path();
        if (folder.empty()) folder = ".";
        checkFolderWritable(folder);
        std::error_code ec;
        if (fs::is_directory(file, ec)) fail(file.string() + ": output is an existing folder");
        checkNotOverwritingInput(file);
        tmp = folder / temporaryName(file);
    }
    // A file inside a staged folder takes no slot: a signal removes the staging folder whole.
    const int slot = staged ? -1 : rememberTemporary(tmp);
    try {
        write(tmp);
        std::error_code ec;
        if (!fs::is_regular_file(fs::symlink_status(tmp, ec))) failEnvironment(file.string() + ": writer produced no file");
        if (tx) {
            tx->add(tmp, staged ? fs::path() : file, slot); // renamed (or its folder renamed) by commit()
            return;
        }
        checkNotOverwritingInput(file); // again: it may have appeared while writing
        fs::rename(tmp, file, ec);
        if (ec) failEnvironment(file.string() + ": cannot rename the temporary file into place: " + ec.message());
        forgetTemporary(slot);
    } catch (...) {
        std::error_code ignore;
        fs::remove(tmp, ignore);
        forgetTemporary(slot);
        throw;
    }
}

void writeTextFile(const fs::path& file, const std::string& text) {
    writeAtomically(file, [&](const fs::path& tmp) {
        // O_EXCL | O_NOFOLLOW: the temporary is a new file, never a link planted under its name.
        int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
        if (fd < 0) failEnvironment(file.string() + ": cannot write: " + std::strerror(errno));
        try {
            writeAllBytes(fd, text.data(), text.size(), file);
        } catch (...) {
            ::close(fd);
            throw;
        }
        if (::close(fd) != 0) failEnvironment(file.string() + ": cannot write: " + std::strerror(errno));
    });
}

// ---- transactions -----------------------------------------------------------------------------

OutputTransaction* OutputTransaction::current() { return tCurrent; }

OutputTransaction::OutputTransaction() : previous_(tCurrent), joined_(tCurrent != nullptr) {
    if (!joined_) tCurrent = this;
}

OutputTransaction::OutputTransaction(const fs::path& folder) : OutputTransaction() {
    if (joined_) return; // the outer transaction decides where its files go
    std::error_code ec;
    if (fs::exists(fs::symlink_status(folder, ec))) {
        if (!fs::is_directory(folder, ec)) fail(folder.string() + ": names an existing file, not a folder");
        return; // an existing folder: its outputs are staged file by file
    }
    folder_ = fs::absolute(folder, ec).lexically_normal();
    if (folder_.filename().empty()) folder_ = folder_.parent_path();
    fs::path parent = folder_.parent_path();
    std::vector<fs::path> missing;
    for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
        missing.push_back(p);
        if (p == p.parent_path()) break;
    }
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
        if (::mkdir(it->c_str(), 0755) != 0 && errno != EEXIST)
            failEnvironment(folder.string() + ": cannot create the folder " + it->string() + ": " + std::strerror(errno));
        createdParents_.push_back(*it);
    }
    checkFolderWritable(parent);
    for (int attempt = 0;; ++attempt) {
        staging_ = parent / temporaryName(folder_);
        // Its slot is published once mkdir has made the folder ours (a slot naming a folder that
        // already existed, another run's, would have a signal remove that one), the signals held
        // back in this thread meanwhile.
        sigset_t held, before;
        sigemptyset(&held);
        for (int sig : kCleanSignals) sigaddset(&held, sig);
        ::pthread_sigmask(SIG_BLOCK, &held, &before);
        const bool made = ::mkdir(staging_.c_str(), 0755) == 0;
        const int err = errno;
        if (made) folderSlots_.push_back(remember(staging_, 4));
        ::pthread_sigmask(SIG_SETMASK, &before, nullptr);
        if (made) break;
        staging_.clear();
        // EEXIST: one left by a killed process of the same PID (a container's PIDs repeat), not ours.
        if (err != EEXIST || attempt == 100)
            failEnvironment(folder.string() + ": cannot create the output folder: " + std::strerror(err));
    }
    std::string mark;
    for (const std::string& field : processMark(std::to_string(::getpid()))) mark += field + "\n";
    // Inside the staging folder (removed with it), and unlinked again before commit renames it.
    const fs::path markFile = staging_ / kStagingMark;
    const int fd = ::open(markFile.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) failEnvironment(folder.string() + ": cannot create the output folder: " + std::strerror(errno));
    const bool written = ::write(fd, mark.data(), mark.size()) == ssize_t(mark.size());
    const int err = errno;
    ::close(fd);
    if (!written) failEnvironment(folder.string() + ": cannot create the output folder: " + std::strerror(err));
}

fs::path OutputTransaction::stagedPath(const fs::path& file) {
    if (staging_.empty()) return {};
    std::error_code ec;
    const fs::path abs = fs::absolute(file, ec).lexically_normal();
    const fs::path rel = abs.lexically_relative(folder_);
    if (rel.empty() || *rel.begin() == "..") return {};
    fs::path dir = staging_;
    for (auto it = rel.begin(); std::next(it) != rel.end(); ++it) { // subfolders (jobs/)
        dir /= *it; // no slot: a signal removes the staging folder with all it holds
        if (::mkdir(dir.c_str(), 0755) == 0) continue;
        const int err = errno;
        if (err != EEXIST) failEnvironment(dir.string() + ": cannot create the folder: " + std::strerror(err));
    }
    return staging_ / rel;
}

void OutputTransaction::add(const fs::path& tmp, const fs::path& target, int slot) {
    pending_.push_back({tmp, target, slot});
}

void OutputTransaction::commit() {
    if (joined_) return;
    // Every check before the first rename, then the renames with the signals held back.
    for (const Pending& p : pending_)
        if (!p.target.empty()) checkNotOverwritingInput(p.target);
    std::error_code ec;
    if (!staging_.empty() && fs::exists(fs::symlink_status(folder_, ec)))
        fail(folder_.string() + ": appeared while the outputs were written; not replaced");
    gCommitting = true;
    std::string error;
    for (const Pending& p : pending_) {
        if (p.target.empty()) continue; // inside the staged folder
        if (::rename(p.tmp.c_str(), p.target.c_str()) != 0 && error.empty())
            error = p.target.string() + ": cannot rename the temporary file into place: " + std::strerror(errno);
    }
    if (!staging_.empty() && error.empty()) {
        ::unlink((staging_ / kStagingMark).c_str()); // the process's mark, not an output
        if (::rename(staging_.c_str(), folder_.c_str()) != 0)
            error = folder_.string() + ": cannot rename the staged folder into place: " + std::strerror(errno);
        else
            staging_.clear();
    }
    if (error.empty()) {
        committed_ = true;
        for (const Pending& p : pending_) forgetTemporary(p.slot);
        for (int s : folderSlots_) forgetTemporary(s);
    }
    gCommitting = false;
    // Only now, every input read: a leftover holding one of them is kept. Best effort: the outputs
    // are in place whatever happens here.
    if (error.empty() && !folderSlots_.empty()) {
        try {
            removeAbandonedStaging(folder_);
        } catch (const std::exception&) {
        }
    }
    if (int sig = gPendingSignal.exchange(0)) dieBy(sig);
    if (!error.empty()) failEnvironment(error);
}

OutputTransaction::~OutputTransaction() {
    if (joined_) return;
    tCurrent = previous_;
    if (committed_) return;
    std::error_code ec;
    for (const Pending& p : pending_) {
        fs::remove(p.tmp, ec);
        forgetTemporary(p.slot);
    }
    if (!staging_.empty()) fs::remove_all(staging_, ec);
    for (int s : folderSlots_) forgetTemporary(s);
    for (auto it = createdParents_.rbegin(); it != createdParents_.rend(); ++it) ::rmdir(it->c_str());
}

} // namespace core
