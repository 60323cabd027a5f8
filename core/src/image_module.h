#pragma once
// The image module (core-internal): every use of OpenImageIO lives in libshadediff_image.so, a
// module beside libshadediff_core.so that core loads on the first image read or write, so a process
// that reads no image never loads OpenImageIO and the ~250 libraries it pulls in (docs/architecture.md).
// core reaches the module through one table of function pointers, returned by one extern "C" function.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "core/image.h"
#include "core/texture.h"

namespace core::detail {

// Bumped whenever the table or a signature in it changes: a module from another build is refused.
inline constexpr int kImageModuleVersion = 1;
inline constexpr const char* kImageModuleEntry = "shadediff_image_module";

struct ImageModule {
    int version;
    // The bytes of `image` encoded in the format of `tmp`'s extension (float or 8-bit storage;
    // `exr`: zip compression and `objectNames` as metadata). Errors name `target`.
    std::vector<unsigned char> (*encodeImage)(const Image& image, const std::filesystem::path& target,
                                              const std::filesystem::path& tmp, bool floatStorage, bool exr,
                                              const std::vector<std::string>& objectNames);
    // core::readImage (core/image_metadata.h), core::detail::textureFileSize (texture_file.h) and
    // core::loadTextureFile (core/texture.h), as documented there.
    Image (*readImage)(const std::filesystem::path& file, const ChannelSelector& select,
                       std::vector<std::string>& objectNames, std::string* namesProblem);
    std::optional<glm::ivec2> (*textureFileSize)(const std::filesystem::path& file);
    Texture (*loadTextureFile)(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace);
};

// The module's table, loaded once (thread-safe) from the folder of libshadediff_core.so. When it
// cannot be loaded: an exit-3 core::Error, one line naming `file` (the image being read or
// written), the module's path and the loader's message.
const ImageModule& imageModule(const std::filesystem::path& file);

// The module's side: the functions its table points to (image_codec.cpp, texture_read.cpp).
namespace codec {
std::vector<unsigned char> encodeImage(const Image& image, const std::filesystem::path& target,
                                       const std::filesystem::path& tmp, bool floatStorage, bool exr,
                                       const std::vector<std::string>& objectNames);
Image readImage(const std::filesystem::path& file, const ChannelSelector& select,
                std::vector<std::string>& objectNames, std::string* namesProblem);
std::optional<glm::ivec2> textureFileSize(const std::filesystem::path& file);
Texture loadTextureFile(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace);
} // namespace codec

} // namespace core::detail

// Exported by the module (built with hidden visibility otherwise); looked up by name with dlsym.
extern "C" __attribute__((visibility("default"))) const core::detail::ImageModule* shadediff_image_module();
