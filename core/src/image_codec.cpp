// The image module's encoder and decoder: writing and reading image files with OpenImageIO, and
// the table core reaches the module through (image_module.h).
#include "image_module.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image_metadata.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "image_open.h"
#include "oiio_error.h"
#include "quiet_stderr.h"

namespace core::detail::codec {

namespace fs = std::filesystem;

std::vector<unsigned char> encodeImage(const Image& image, const fs::path& target, const fs::path& tmp,
                                       bool floatStorage, bool exr, const std::vector<std::string>& objectNames) {
    // Encoded into memory: the caller writes the bytes with every write(2) checked, as OIIO's
    // writers (libpng's fwrite among them) do not report a write that fails part-way.
    const int nc = int(image.channels.size());
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(tmp.string());
    if (!out)
        failEnvironment(target.string() +
                        ": cannot create an image writer: " + takeOiioError<OIIO::ImageOutput>(nullptr));
    if (!out->supports("ioproxy") || !out->set_ioproxy(&memory))
        failEnvironment(target.string() + ": the " + out->format_name() + " writer cannot encode into memory");
    const OIIO::TypeDesc type = floatStorage ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(image.width, image.height, nc, type);
    spec.channelnames = image.channels;
    spec.alpha_channel = image.channelIndex("A");
    spec.z_channel = -1; // depth.Z is a layer of its own, not the deep/Z channel of the file
    if (exr) {
        spec.attribute("compression", "zip"); // lossless
        if (!objectNames.empty()) spec.attribute(kObjectNamesAttribute, nlohmann::json(objectNames).dump());
    }
    if (!floatStorage) spec.attribute("oiio:ColorSpace", "sRGB");
    // Our colour is never premultiplied by alpha: keep OIIO from dividing it on the way out.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(tmp.string(), spec)) {
        std::string msg = takeOiioError(out.get());
        failEnvironment(target.string() + ": cannot write image: " + msg);
    }
    bool ok;
    if (floatStorage) {
        ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
    } else {
        // Quantized here (clamp, round to nearest) so the stored bytes do not depend on OIIO.
        std::vector<unsigned char> bytes(image.pixels.size());
        for (size_t i = 0; i < bytes.size(); ++i) {
            float v = image.pixels[i];
            v = (v == v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
            bytes[i] = static_cast<unsigned char>(std::lround(v * 255.0f));
        }
        ok = out->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    }
    if (!ok) {
        std::string msg = takeOiioError(out.get());
        out->close();
        failEnvironment(target.string() + ": cannot write image: " + msg);
    }
    if (!out->close()) failEnvironment(target.string() + ": cannot write image: " + takeOiioError(out.get()));
    out.reset();
    return encoded;
}

Image readImage(const fs::path& file, const ChannelSelector& select, std::vector<std::string>& objectNames,
                std::string* namesProblem) {
    if (namesProblem) namesProblem->clear();
    const std::string name = file.string();
    InputFile source(file, "image", kMaxImageFileBytes);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1); // values as stored, never premultiplied by OIIO
    detail::QuietStderr quiet; // libpng's own "libpng error: ..." line (the text reaches us anyway)
    std::string openError;
    detail::OpenedImage opened = detail::openImage(source, config, openError);
    std::unique_ptr<OIIO::ImageInput>& in = opened.input;
    if (!in) fail(name + ": cannot read image: " + openError);
    // Every failure from here on closes the file and takes OIIO's pending error first, so nothing
    // is left for OIIO to print later and the message is ours alone.
    auto refuse = [&](const std::string& what) {
        takeOiioError(in.get());
        in->close();
        takeOiioError(in.get());
        fail(name + ": cannot read image: " + what);
    };
    const OIIO::ImageSpec spec = in->spec();
    const int nc = spec.nchannels;
    if (spec.deep) refuse("it is a deep image (deep OpenEXR: several samples per pixel); compare reads flat images");
    // A second part (EXR multi-part, multi-page TIFF) would be ignored without a word: refused.
    if (in->seek_subimage(1, 0)) {
        int parts = 1;
        while (parts < 1000 && in->seek_subimage(parts, 0)) ++parts;
        refuse("it holds " + std::to_string(parts) + (parts >= 1000 ? "+" : "") +
               " parts (subimages); compare reads single-part images: extract one first (oiiotool FILE "
               "--subimage 0 -o part.exr)");
    }
    takeOiioError(in.get()); // seek_subimage(1) of a one-part file leaves an error behind
    if (!in->seek_subimage(0, 0)) refuse(takeOiioError(in.get()));
    // Checked from the header, before pixel memory is allocated: no render is larger than this.
    if (spec.width > kMaxImageSize || spec.height > kMaxImageSize)
        refuse("it is " + std::to_string(spec.width) + " x " + std::to_string(spec.height) + ", over the limit of " +
               std::to_string(kMaxImageSize) + " x " + std::to_string(kMaxImageSize) + " pixels");
    if (spec.width <= 0 || spec.height <= 0 || nc <= 0)
        refuse("unsupported size " + std::to_string(spec.width) + " x " + std::to_string(spec.height) + " x " +
               std::to_string(nc) + " channels");
    std::vector<std::string> names = spec.channelnames;
    names.resize(size_t(nc));
    for (int c = 0; c < nc; ++c)
        if (names[size_t(c)].empty()) names[size_t(c)] = "channel" + std::to_string(c);
    std::vector<int> keep;
    if (select) keep = select(names);
    else
        for (int c = 0; c < nc; ++c) keep.push_back(c);
    std::sort(keep.begin(), keep.end());
    keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
    SD_CHECK(std::all_of(keep.begin(), keep.end(), [nc](int c) { return c >= 0 && c < nc; }));
    if (keep.empty()) keep.push_back(0); // the caller's error (no RGB) names what is missing
    const int lo = keep.front(), hi = keep.back() + 1;

    // Memory, before any pixel is allocated: our float copy of the channels kept plus the decoder's
    // buffer (some decoders, PNG's among them, hold the whole image as stored).
    const size_t pixels = size_t(spec.width) * size_t(spec.height);
    const double need = double(pixels) * (double(keep.size()) * sizeof(float) + double(nc) * double(spec.format.size()));
    const size_t available = availableMemoryBytes();
    if (need > double(available))
        refuse(std::to_string(spec.width) + " x " + std::to_string(spec.height) + " with " + std::to_string(nc) +
               " channels needs about " + std::to_string(size_t(need / (1024.0 * 1024.0))) + " MiB, more than the " +
               std::to_string(available / (1024 * 1024)) + " MiB of memory available");

    Image img;
    img.width = spec.width;
    img.height = spec.height;
    for (int c : keep) img.channels.push_back(names[size_t(c)]);
    const size_t nk = keep.size(), span = size_t(hi - lo);
    // The channels lo .. hi - 1 of a band of rows at a time (the whole image for tiled files), so
    // unused channels never take a full-size buffer. Every read is checked for its return value
    // and for an error left pending: TIFF, JPEG and TGA readers report a truncated file only that
    // way, and would otherwise hand out black pixels.
    // The first band goes through a band buffer and only then is the whole image allocated (the
    // file has shown itself an image). When the kept channels are lo .. hi - 1 without a gap (the
    // RGB of a PNG, most selections), every later band is read straight into the image.
    const bool tiled = spec.tile_width > 0;
    const bool direct = span == nk;
    const int band = tiled ? spec.height : std::max(1, int((size_t(1) << 22) / (size_t(spec.width) * span)));
    std::vector<float> raw;
    for (int y0 = 0; y0 < spec.height; y0 += band) {
        const int y1 = std::min(spec.height, y0 + band);
        const size_t n = size_t(y1 - y0) * size_t(spec.width);
        const bool buffered = !direct || y0 == 0;
        if (buffered) raw.resize(n * span);
        if (y0 > 0) img.pixels.resize(size_t(y1) * size_t(spec.width) * nk); // within the capacity reserved
        float* into = buffered ? raw.data() : img.pixels.data() + size_t(y0) * size_t(spec.width) * nk;
        bool ok = tiled ? in->read_image(0, 0, lo, hi, OIIO::TypeDesc::FLOAT, into)
                        : in->read_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, lo, hi, OIIO::TypeDesc::FLOAT,
                                             into);
        if (!ok || in->has_error()) {
            std::string msg = takeOiioError(in.get());
            in->close();
            takeOiioError(in.get());
            fail(name + ": cannot read image pixels (rows " + std::to_string(y0) + " .. " + std::to_string(y1 - 1) +
                 "): " + msg);
        }
        if (y0 == 0) { // the first band read: the file is an image
            img.pixels.reserve(pixels * nk);
            img.pixels.resize(n * nk);
        }
        if (!buffered) continue;
        if (direct) {
            std::copy(raw.begin(), raw.end(), img.pixels.begin());
            raw = std::vector<float>(); // later bands need no buffer
            continue;
        }
        float* out = img.pixels.data() + size_t(y0) * size_t(spec.width) * nk;
        for (size_t i = 0; i < n; ++i)
            for (size_t k = 0; k < nk; ++k) out[i * nk + k] = raw[i * span + size_t(keep[k] - lo)];
    }
    img.format = in->format_name();
    const OIIO::TypeDesc stored = spec.format;
    const bool isFloat = stored.basetype == OIIO::TypeDesc::FLOAT ||
                         stored.basetype == OIIO::TypeDesc::HALF || stored.basetype == OIIO::TypeDesc::DOUBLE;
    img.bitsPerChannel = spec.get_int_attribute("oiio:BitsPerSample", int(stored.size() * 8));
    img.linear = isFloat || spec.get_string_attribute("oiio:ColorSpace") == "Linear";
    objectNames.clear();
    if (const OIIO::ParamValue* p = spec.find_attribute(kObjectNamesAttribute)) {
        nlohmann::json j = nlohmann::json::parse(p->type() == OIIO::TypeDesc::STRING ? p->get_string() : "",
                                                 nullptr, false);
        bool ok = j.is_array() && j.size() <= size_t(1) << 24;
        for (size_t i = 0; ok && i < j.size(); ++i) ok = j[i].is_string() && !j[i].get<std::string>().empty();
        const std::string problem = std::string("its '") + kObjectNamesAttribute +
                                    "' metadata is not a JSON array of non-empty object names";
        if (!ok && !namesProblem) refuse(problem);
        if (!ok) *namesProblem = problem;
        else
            for (const auto& n : j) objectNames.push_back(n.get<std::string>());
    }
    bool closed = in->close();
    if (!closed || in->has_error()) {
        std::string msg = takeOiioError(in.get());
        fail(name + ": cannot read image: " + msg);
    }
    takeOiioError(in.get()); // nothing may stay pending for OIIO to print later
    return img;
}

} // namespace core::detail::codec

const core::detail::ImageModule* shadediff_image_module() {
    namespace codec = core::detail::codec;
    static const core::detail::ImageModule table{core::detail::kImageModuleVersion, codec::encodeImage,
                                                 codec::readImage, codec::textureFileSize, codec::loadTextureFile};
    return &table;
}
