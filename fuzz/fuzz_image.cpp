// Fuzzes image reading for `compare` (core::readImage). The first byte picks the file extension
// (OpenImageIO chooses the reader by extension first), the rest is the file.
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static fuzz::Scratch scratch;
    static const char* const kExtensions[] = {".png", ".exr", ".jpg", ".tif", ".hdr", ".ppm", ".bmp", ".tga"};
    if (size < 1) return 0;
    scratch.clear();
    std::string name = std::string("image") + kExtensions[data[0] % 8];
    if (!scratch.write(name, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1))) return 0;
    try {
        core::Image image = core::readImage(scratch.dir() / name);
        SD_CHECK(image.width >= 1 && image.height >= 1 && !image.channels.empty());
        SD_CHECK(image.pixels.size() == size_t(image.width) * size_t(image.height) * image.channels.size());
    } catch (const core::Error&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz_image: exception other than core::Error: %s\n", e.what());
        std::abort();
    }
    return 0;
}
