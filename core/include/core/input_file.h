#pragma once
// Every file shadediff reads (scene, suite, manifest, job files, OBJ, MTL, textures, images) is
// opened here, once: O_RDONLY | O_NONBLOCK | O_CLOEXEC (a FIFO or a device never blocks the open),
// checked with fstat on that descriptor to be a regular file no larger than its limit and than the
// memory available, and then read from that same descriptor, so the file that was checked is the
// file that is read. Each file opened is remembered by device and inode: no output may replace it
// (core/output_file.h).
#include <sys/types.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace core {

// Size limits, in bytes, by kind of file (each also bounded by the memory available).
constexpr uint64_t kMaxTextFileBytes = uint64_t(256) << 20;  // scene, suite, manifest, job, MTL: 256 MiB
constexpr uint64_t kMaxMeshFileBytes = uint64_t(16) << 30;   // OBJ: 16 GiB (2^31 triangles of text)
constexpr uint64_t kMaxImageFileBytes = uint64_t(64) << 30;  // images, textures: 64 GiB (23-layer float EXR)

// An input file, open and checked. Errors (exit 2) name the file and say what it is instead: not
// found, a folder, a FIFO, a device, a socket, a symbolic-link loop, no permission, too large.
class InputFile {
  public:
    // `what` names the kind of file in messages ("scene file", "OBJ file", "image", ...).
    InputFile(const std::filesystem::path& file, const std::string& what, uint64_t maxBytes);
    ~InputFile();
    InputFile(const InputFile&) = delete;
    InputFile& operator=(const InputFile&) = delete;

    const std::filesystem::path& path() const { return path_; }
    uint64_t size() const { return size_; } // from fstat on the open descriptor
    // The whole file, exactly size() bytes, read from the descriptor (exit 2 when it shrank).
    std::string readAll();
    // A stdio stream on the descriptor, positioned at 0, owned by this object (for libraries that
    // read through a FILE*).
    FILE* stream();

  private:
    std::filesystem::path path_;
    std::string what_;
    int fd_ = -1;
    FILE* stream_ = nullptr;
    uint64_t size_ = 0;
};

// Opens, checks and reads a whole file (see InputFile).
std::string readInputFile(const std::filesystem::path& file, const std::string& what,
                          uint64_t maxBytes = kMaxTextFileBytes);

// Turns on remembering the inputs opened (the `shadediff` executable does, first thing): from then
// on no output may replace one of them. Off by default, so that a program using the libraries may
// write a file, read it back and write it again.
void rememberInputs(bool on = true);

// The input whose device and inode are those of `dev`/`ino` ("" when none was read).
std::string inputWithIdentity(dev_t dev, ino_t ino);

} // namespace core
