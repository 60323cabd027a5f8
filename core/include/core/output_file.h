#pragma once
// Writing outputs so that nothing is lost: every output goes to a temporary name first and is
// renamed onto its target only when complete; several outputs of one command are put in place
// together (OutputTransaction); temporaries are removed on an error and on SIGINT, SIGTERM or
// SIGHUP; no output may replace a file the process read (compared by device and inode, through
// links). The rules are in docs/hardening.md ("Outputs").
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace core {

// Runs write(tmp) with a temporary path next to `file` (same folder, the real extension last, so
// writers pick the format), then renames it onto `file`. On any exception the temporary is removed
// and nothing at `file` changes. Inside an OutputTransaction of this thread the rename waits for
// commit(). Errors: the folder missing or not writable (exit 3); `file` a folder, or a file this
// process read, or a link to one (exit 2).
void writeAtomically(const std::filesystem::path& file,
                     const std::function<void(const std::filesystem::path& tmp)>& write);

// writeAtomically with `text` as the content, every write(2) checked (a full disk is exit 3).
void writeTextFile(const std::filesystem::path& file, const std::string& text);

// Writes all of `size` bytes to fd and flushes them to the disk; a failure (ENOSPC, EFBIG, EIO) is
// an exit-3 error naming `target`.
void writeAllBytes(int fd, const void* data, size_t size, const std::filesystem::path& target);

// Refuses (exit 2) when `output` is the same file as any of `inputs` or as any file this process
// has read (core/input_file.h), directly or through a symbolic link; for a missing output, when
// its absolute path equals an input's.
void checkNotOverwritingInput(const std::filesystem::path& output,
                              const std::vector<std::filesystem::path>& inputs = {});

// Checks, before any work, every output a command will write: no path given twice (or two names of
// one file), none an existing folder or an input (exit 2), each one's folder existing and
// writable (exit 3). Nothing is created.
void checkOutputs(const std::vector<std::filesystem::path>& outputs,
                  const std::vector<std::filesystem::path>& inputs = {});

// Checks, before any work, a folder a command will create or fill: not an existing file (exit 2),
// its nearest existing ancestor a writable folder (exit 3). Nothing is created.
void checkOutputFolder(const std::filesystem::path& folder);

// The outputs written (by writeAtomically, on this thread) while a transaction is open are put in
// place together by commit(), with SIGINT/SIGTERM/SIGHUP held back until the last rename; without
// commit() (an exception, a signal) every one is removed and the targets keep what they held.
// With a folder: when it does not exist yet, everything under it is written into a hidden sibling
// folder that commit() renames into place in one step (the folder appears complete or not at all).
// A transaction opened inside another one on the same thread joins it (its commit is the outer's).
class OutputTransaction {
  public:
    OutputTransaction();
    explicit OutputTransaction(const std::filesystem::path& folder);
    ~OutputTransaction();
    OutputTransaction(const OutputTransaction&) = delete;
    OutputTransaction& operator=(const OutputTransaction&) = delete;
    void commit();

    // For writeAtomically: the staged path for `file`, or "" when it is not under a staged folder.
    std::filesystem::path stagedPath(const std::filesystem::path& file);
    // For writeAtomically: `tmp` is complete and goes onto `target` at commit (temp slot `slot`).
    void add(const std::filesystem::path& tmp, const std::filesystem::path& target, int slot);
    static OutputTransaction* current();

  private:
    struct Pending {
        std::filesystem::path tmp, target;
        int slot;
    };
    std::vector<Pending> pending_;
    std::filesystem::path folder_, staging_;
    std::vector<std::filesystem::path> createdParents_; // made for the folder; removed when empty
    std::vector<int> folderSlots_;
    OutputTransaction* previous_ = nullptr;
    bool joined_ = false; // opened inside another: does nothing itself
    bool committed_ = false;
};

// Temporaries removed when SIGINT, SIGTERM or SIGHUP ends the process (the handler unlinks the
// files, removes the folders, then re-raises the signal). The first call installs the handlers
// (where the signal is not ignored) and ignores SIGXFSZ, so that a file-size limit is a failed
// write (exit 3). Returns a slot for forgetTemporary (-1 when the table is full: still removed
// on errors, not on signals).
int rememberTemporary(const std::filesystem::path& path, bool folder = false);
void forgetTemporary(int slot);
// Removes every remembered temporary now, touching no allocator (async-signal-safe): for a
// handler that ends the process itself (the viewer's lost display).
void removeRememberedTemporaries();

} // namespace core
