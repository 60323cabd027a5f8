#pragma once
// Opening an image with OpenImageIO, one open at a time (core-internal).
//
// When a file's content does not match its extension (a PNG named .exr), OpenImageIO 2.4 falls back
// to trying its other readers, and that fallback is not safe while another thread opens a file:
// `compare` decodes both images at once, and the same mislabelled file then opened on some runs
// and failed ("is not an OpenEXR file") on others. The open is serialized; decoding, the slow part,
// still runs in parallel.
#include <memory>
#include <mutex>
#include <string>

#include <OpenImageIO/imageio.h>

namespace core::detail {

inline std::unique_ptr<OIIO::ImageInput> openImageInput(const std::string& name, const OIIO::ImageSpec& config) {
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    return OIIO::ImageInput::open(name, &config);
}

} // namespace core::detail
