#pragma once
// Images in memory and on disk. Row 0 is the TOP row everywhere here, as in every image file.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/output_file.h" // writeAtomically, checkNotOverwritingInput

namespace core {

// A render with every AOV of docs/shading-model.md, one entry per pixel, row 0 = top.
struct Frame {
    int width = 0;
    int height = 0;
    std::vector<glm::vec4> color;     // total I, A = 1 where a surface is seen
    std::vector<glm::vec3> ambient;
    std::vector<glm::vec3> diffuse;
    std::vector<glm::vec3> specular;
    std::vector<glm::vec3> emission;
    std::vector<glm::vec3> normal;    // world-space shading normal (after the two-sided flip)
    std::vector<float> depth;         // view-space distance along the view axis; 0 on background
    std::vector<uint32_t> object;     // object index + 1; 0 on background
    std::vector<glm::vec2> uv;

    // Allocates every layer, background everywhere (color = (bg, 0)).
    void resize(int w, int h, glm::vec3 background);
    size_t pixelCount() const { return size_t(width) * size_t(height); }
};

// The AOV layer names accepted by --aov, in the order the EXR writer and the viewer's A key use:
// the one table (the viewer's kAovs takes its names from here by index).
inline constexpr const char* kAovNames[] = {"color",  "ambient", "diffuse", "specular", "emission",
                                            "normal", "depth",   "object",  "uv"};
const std::vector<std::string>& aovNames(); // kAovNames as strings

// A generic float image: interleaved channels with names as in an EXR file ("R", "specular.G").
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::string> channels;
    std::vector<float> pixels;        // width * height * channels.size(), row 0 = top
    bool linear = true;               // false: 8-bit sRGB-encoded values (as stored, normalized)
    std::string format;               // "openexr", "png", ... as OpenImageIO names it
    int bitsPerChannel = 32;

    int channelIndex(const std::string& name) const; // -1 when absent
    float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels.size() + c]; }
};

// Writes a frame. ".exr": every layer, named as in the spec (R G B A, ambient.R, ..., object.id).
// Other extensions: the total (or the layer `aov`), clamped to [0, 1] and sRGB-encoded for 8-bit
// formats. Written to a temporary file in the same folder and renamed into place.
// Errors: unknown extension or AOV (exit 2); folder missing or not writable (exit 3).
void writeFrame(const Frame& frame, const std::filesystem::path& file,
                const std::optional<std::string>& aov = std::nullopt);

// Extracts one layer as a generic image (channels named as in the EXR).
Image frameLayer(const Frame& frame, const std::string& aov);
// Everything as one multi-channel image (the EXR layout).
Image frameAllLayers(const Frame& frame);

// Writes a generic image, atomically; 8-bit formats get values clamped to [0, 1] and written as
// they are (no transfer function: encode before calling when the values are linear).
void writeImage(const Image& image, const std::filesystem::path& file);
// Refuses (exit 2) a file name whose extension writeImage cannot write, before anything is made.
void checkImageOutputName(const std::filesystem::path& file);

// Which channels of a file to read, given all its channel names: their indices (any order; the
// image keeps file order). Unset: every channel.
using ChannelSelector = std::function<std::vector<int>(const std::vector<std::string>& names)>;

// Reads any format OpenImageIO reads; integer formats are normalized to [0, 1] as stored. Only the
// channels `select` picks are read. Throws core::Error (exit 2) naming the file when it cannot be
// read, when the decoder reports an error at any point (a truncated file is never read as black),
// when it is a deep or multi-part file, or when its pixels would not fit the available memory.
Image readImage(const std::filesystem::path& file, const ChannelSelector& select = {});

// Why an existing-looking path names no file: "no such file", "a symbolic link loop (ELOOP)", "a
// symbolic link to a missing file ('target')". For messages about a path fs::exists refused.
std::string whyNotFound(const std::filesystem::path& file);

} // namespace core
