// The image module's texture reader: texture files read with OpenImageIO (image_module.h).
#include <algorithm>
#include <cmath>
#include <memory>

#include <OpenImageIO/imageio.h>

#include "core/error.h"
#include "core/input_file.h"
#include "core/scene.h"
#include "core/texture.h"
#include "image_module.h"
#include "image_open.h"
#include "oiio_error.h"
#include "quiet_stderr.h"

namespace core::detail::codec {

std::optional<glm::ivec2> textureFileSize(const std::filesystem::path& file) {
    try {
        InputFile source(file, "texture file", kMaxImageFileBytes);
        OIIO::ImageSpec config;
        detail::QuietStderr quiet;
        std::string openError;
        detail::OpenedImage opened = detail::openImage(source, config, openError);
        if (!opened.input) {
            (void)takeOiioError<OIIO::ImageInput>(nullptr);
            return std::nullopt;
        }
        const glm::ivec2 size(opened.input->spec().width, opened.input->spec().height);
        opened.input->close();
        (void)takeOiioError(opened.input.get());
        return size;
    } catch (const Error&) {
        return std::nullopt;
    }
}

Texture loadTextureFile(const std::filesystem::path& file, std::optional<ColorSpace> colorSpace) {
    const std::string name = file.string();
    InputFile source(file, "texture file", kMaxImageFileBytes);
    // Texels as stored in the file: OIIO would otherwise premultiply PNG/TIFF colour by alpha,
    // which glTexImage2D does not do.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    detail::QuietStderr quiet; // libpng's own "libpng error: ..." line (the text reaches us anyway)
    std::string openError;
    detail::OpenedImage opened = detail::openImage(source, config, openError);
    std::unique_ptr<OIIO::ImageInput>& in = opened.input;
    if (!in) fail(name + ": cannot read texture: " + openError);
    const OIIO::ImageSpec& spec = in->spec();
    const int w = spec.width, h = spec.height, nc = spec.nchannels;
    if (spec.deep) {
        in->close();
        takeOiioError(in.get());
        fail(name + ": cannot read texture: it is a deep image (deep OpenEXR); textures are flat images");
    }
    // Checked from the header, before any pixel memory is allocated.
    if (w <= 0 || h <= 0 || w > kMaxTextureSize || h > kMaxTextureSize) {
        in->close();
        fail(name + ": texture size " + std::to_string(w) + " x " + std::to_string(h) + " outside 1 .. " +
             std::to_string(kMaxTextureSize) + " texels per side");
    }
    if (nc < 1) {
        in->close();
        fail(name + ": texture has no channels");
    }
    Texture tex;
    tex.name = name;
    tex.width = w;
    tex.height = h;
    tex.texels.resize(size_t(w) * size_t(h));
    // The spec's default: sRGB for 8-bit images (and fewer bits: palettes, 1-bit), linear for
    // everything deeper (16-bit integers, half, float), decided by the stored pixel format.
    const int bits = spec.get_int_attribute("oiio:BitsPerSample", int(spec.format.size() * 8));
    const bool eightBit = bits <= 8 && (spec.format.basetype == OIIO::TypeDesc::UINT8 ||
                                        spec.format.basetype == OIIO::TypeDesc::INT8);
    tex.colorSpace = colorSpace.value_or(eightBit ? ColorSpace::Srgb : ColorSpace::Linear);
    const bool decode = tex.colorSpace == ColorSpace::Srgb;
    auto rgb = [decode](float v) { return decode ? srgbToLinear(v) : v; };
    // A band of rows at a time, so a large texture does not need a second full-size float copy.
    const int band = std::max(1, int((size_t(1) << 22) / (size_t(w) * size_t(nc))));
    std::vector<float> raw(size_t(std::min(band, h)) * size_t(w) * size_t(nc));
    for (int y0 = 0; y0 < h; y0 += band) {
        const int y1 = std::min(h, y0 + band);
        // A pending error counts too: TIFF, JPEG and TGA readers report a truncated file only that
        // way, and would otherwise hand out black texels.
        if (!in->read_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, 0, nc, OIIO::TypeDesc::FLOAT,
                                raw.data()) ||
            in->has_error()) {
            std::string msg = takeOiioError(in.get());
            in->close();
            fail(name + ": cannot read texture pixels: " + msg);
        }
        for (int y = y0; y < y1; ++y) {
            const int row = h - 1 - y; // file row 0 is the top; GL row 0 is the bottom
            for (int x = 0; x < w; ++x) {
                const float* p = &raw[(size_t(y - y0) * size_t(w) + size_t(x)) * size_t(nc)];
                glm::vec4 t;
                switch (nc) {
                case 1:
                    t = glm::vec4(rgb(p[0]), rgb(p[0]), rgb(p[0]), 1.0f);
                    break;
                case 2:
                    t = glm::vec4(rgb(p[0]), rgb(p[0]), rgb(p[0]), p[1]);
                    break;
                case 3:
                    t = glm::vec4(rgb(p[0]), rgb(p[1]), rgb(p[2]), 1.0f);
                    break;
                default:
                    t = glm::vec4(rgb(p[0]), rgb(p[1]), rgb(p[2]), p[3]);
                    break; // extra channels ignored
                }
                // A texel multiplies the material's colours: bounded like them (kMaxColor), and
                // never NaN or inf, which would reach every pixel it is sampled into.
                for (int k = 0; k < 4; ++k)
                    if (!(std::fabs(t[k]) <= float(kMaxColor))) {
                        in->close();
                        takeOiioError(in.get());
                        fail(name + ": texel (" + std::to_string(x) + ", " + std::to_string(y) + ") holds " +
                             std::to_string(t[k]) + ": texels must be finite and within +-" +
                             std::to_string(int(kMaxColor)));
                    }
                tex.texels[size_t(row) * size_t(w) + size_t(x)] = t;
            }
        }
    }
    if (!in->close() || in->has_error()) fail(name + ": cannot read texture: " + takeOiioError(in.get()));
    takeOiioError(in.get()); // nothing may stay pending for OIIO to print later
    return tex;
}

} // namespace core::detail::codec
