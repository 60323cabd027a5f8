// Opening input files: one rule for every reader (core/input_file.h).
#include "core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <utility>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"

namespace core {

namespace fs = std::filesystem;

namespace {

// Every input opened by this process: (device, inode) -> the path it was opened as.
std::mutex gInputsMutex;
bool gRemember = false;
std::map<std::pair<dev_t, ino_t>, std::string>& inputs() {
    static std::map<std::pair<dev_t, ino_t>, std::string> map;
    return map;
}

std::string kindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

std::string mib(uint64_t bytes) { return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB"; }

} // namespace

InputFile::InputFile(const fs::path& file, const std::string& what, uint64_t maxBytes)
    : path_(file), what_(what) {
    const std::string name = file.string();
    if (name.empty()) fail("the " + what + " name is empty");
    fd_ = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd_ < 0) {
        const int e = errno;
        if (e == ENOENT) fail(name + ": " + what + " not found: " + whyNotFound(file));
        if (e == ELOOP) fail(name + ": cannot read the " + what + ": " + whyNotFound(file));
        if (e == EACCES) fail(name + ": cannot read the " + what + ": permission denied");
        if (e == ENOTDIR) fail(name + ": " + what + " not found (a part of the path is not a folder)");
        if (e == ENXIO) fail(name + ": cannot read the " + what + ": it is a socket or a device without a reader, not a regular file");
        fail(name + ": cannot read the " + what + ": " + std::strerror(e));
    }
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
        const int e = errno;
        ::close(fd_);
        fd_ = -1;
        fail(name + ": cannot read the " + what + ": " + std::strerror(e));
    }
    auto refuse = [&](const std::string& why) {
        ::close(fd_);
        fd_ = -1;
        fail(name + ": cannot read the " + what + ": " + why);
    };
    if (!S_ISREG(st.st_mode)) refuse("it is " + kindOf(st.st_mode) + ", not a regular file");
    size_ = uint64_t(st.st_size);
    if (size_ > maxBytes)
        refuse(mib(size_) + ", over the limit of " + mib(maxBytes) + " for a " + what);
    const uint64_t avail = availableMemoryBytes();
    if (size_ > avail) refuse(mib(size_) + ", more than the memory available (" + mib(avail) + ")");
    // Back to blocking reads (a regular file never blocks; this keeps stdio's reads plain).
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) & ~O_NONBLOCK);
    std::lock_guard<std::mutex> lock(gInputsMutex);
    if (gRemember) inputs().emplace(std::make_pair(st.st_dev, st.st_ino), name);
}

InputFile::~InputFile() {
    if (stream_) std::fclose(stream_); // closes fd_ too
    else if (fd_ >= 0) ::close(fd_);
}

std::string InputFile::readAll() {
    std::string bytes(size_t(size_), '\0');
    size_t done = 0;
    while (done < bytes.size()) {
        ssize_t n = ::pread(fd_, bytes.data() + done, bytes.size() - done, off_t(done));
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) fail(path_.string() + ": cannot read the " + what_ + ": " + std::strerror(errno));
        if (n == 0) fail(path_.string() + ": cannot read the " + what_ + ": it became shorter while being read");
        done += size_t(n);
    }
    return bytes;
}

FILE* InputFile::stream() {
    if (!stream_) {
        stream_ = ::fdopen(fd_, "rb");
        if (!stream_) fail(path_.string() + ": cannot read the " + what_ + ": " + std::strerror(errno));
    }
    std::rewind(stream_);
    return stream_;
}

std::string readInputFile(const fs::path& file, const std::string& what, uint64_t maxBytes) {
    InputFile in(file, what, maxBytes);
    return in.readAll();
}

void rememberInputs(bool on) {
    std::lock_guard<std::mutex> lock(gInputsMutex);
    gRemember = on;
}

std::string inputWithIdentity(dev_t dev, ino_t ino) {
    std::lock_guard<std::mutex> lock(gInputsMutex);
    auto it = inputs().find({dev, ino});
    return it == inputs().end() ? std::string() : it->second;
}

} // namespace core
