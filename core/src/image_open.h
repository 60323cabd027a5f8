#pragma once
// Opening an image file for OpenImageIO through a checked InputFile (core-internal): the reader
// reads from the descriptor that was checked, never by name (core/input_file.h).
#include <memory>
#include <string>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/input_file.h"

namespace core::detail {

// An image open for reading from `file` through `proxy` (which must outlive the result): the
// reader of the file's extension first, then every other reader that takes an IOProxy, in a fixed
// order (a PNG named .exr reads as a PNG on every run). nullptr with `error` set when none opens it.
struct OpenedImage {
    std::unique_ptr<OIIO::Filesystem::IOFile> proxy;
    std::unique_ptr<OIIO::ImageInput> input;
};
OpenedImage openImage(InputFile& file, const OIIO::ImageSpec& config, std::string& error);

} // namespace core::detail
