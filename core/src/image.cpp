#include "core/image.h"
#include "core/image_metadata.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <iterator>
#include <memory>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <fcntl.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "oiio_error.h"
#include "core/scene.h"
#include "core/texture.h"
#include "core/input_file.h"
#include "core/output_file.h"
#include "image_open.h"
#include "quiet_stderr.h"

namespace core {

namespace fs = std::filesystem;

void Frame::resize(int w, int h, glm::vec3 background) {
    SD_CHECK(w >= 0 && h >= 0);
    width = w;
    height = h;
    const size_t n = pixelCount();
    color.assign(n, glm::vec4(background, 0.0f));
    ambient.assign(n, glm::vec3(0));
    diffuse.assign(n, glm::vec3(0));
    specular.assign(n, glm::vec3(0));
    emission.assign(n, glm::vec3(0));
    normal.assign(n, glm::vec3(0));
    depth.assign(n, 0.0f);
    object.assign(n, 0u);
    uv.assign(n, glm::vec2(0));
}

const std::vector<std::string>& aovNames() {
    static const std::vector<std::string> names(std::begin(kAovNames), std::end(kAovNames));
    return names;
}

int Image::channelIndex(const std::string& name) const {
    auto it = std::find(channels.begin(), channels.end(), name);
    return it == channels.end() ? -1 : int(it - channels.begin());
}

namespace {

std::string allowedAovs() {
    std::string s;
    for (const std::string& n : aovNames()) {
        if (!s.empty()) s += ", ";
        s += n;
    }
    return s;
}

bool isAov(const std::string& name) {
    const auto& names = aovNames();
    return std::find(names.begin(), names.end(), name) != names.end();
}

void checkFrame(const Frame& f) {
    const size_t n = f.pixelCount();
    SD_CHECK(f.color.size() == n && f.ambient.size() == n && f.diffuse.size() == n &&
             f.specular.size() == n && f.emission.size() == n && f.normal.size() == n &&
             f.depth.size() == n && f.object.size() == n && f.uv.size() == n);
}

// The channel names of one layer, exactly as docs/shading-model.md names them in an EXR file.
std::vector<std::string> layerChannels(const std::string& aov) {
    if (aov == "color") return {"R", "G", "B", "A"};
    if (aov == "normal") return {"normal.X", "normal.Y", "normal.Z"};
    if (aov == "depth") return {"depth.Z"};
    if (aov == "object") return {"object.id"};
    if (aov == "uv") return {"uv.U", "uv.V"};
    return {aov + ".R", aov + ".G", aov + ".B"}; // ambient, diffuse, specular, emission
}

// Appends pixel i of one layer to out, in the order of layerChannels(aov).
void appendPixel(const Frame& f, const std::string& aov, size_t i, std::vector<float>& out) {
    auto push3 = [&out](const glm::vec3& v) { out.insert(out.end(), {v.x, v.y, v.z}); };
    if (aov == "color")
        out.insert(out.end(), {f.color[i].r, f.color[i].g, f.color[i].b, f.color[i].a});
    else if (aov == "ambient")
        push3(f.ambient[i]);
    else if (aov == "diffuse")
        push3(f.diffuse[i]);
    else if (aov == "specular")
        push3(f.specular[i]);
    else if (aov == "emission")
        push3(f.emission[i]);
    else if (aov == "normal")
        push3(f.normal[i]);
    else if (aov == "depth")
        out.push_back(f.depth[i]);
    else if (aov == "object")
        out.push_back(float(f.object[i])); // exact up to 2^24 objects
    else if (aov == "uv")
        out.insert(out.end(), {f.uv[i].x, f.uv[i].y});
    else
        SD_CHECK(false && "unknown AOV");
}

Image layersImage(const Frame& f, const std::vector<std::string>& aovs) {
    checkFrame(f);
    Image img;
    img.width = f.width;
    img.height = f.height;
    for (const std::string& a : aovs)
        for (std::string& c : layerChannels(a))
            img.channels.push_back(std::move(c));
    img.pixels.reserve(f.pixelCount() * img.channels.size());
    for (size_t i = 0; i < f.pixelCount(); ++i)
        for (const std::string& a : aovs)
            appendPixel(f, a, i, img.pixels);
    img.format = "openexr";
    return img;
}

enum class Storage { Float, Byte };
struct FormatInfo {
    const char* ext;
    Storage storage;
};
// Extensions writeImage accepts. 8-bit formats store values in [0, 1] as 0..255; float formats
// store float32 as is.
constexpr FormatInfo kFormats[] = {
    {".exr", Storage::Float}, {".tif", Storage::Float}, {".tiff", Storage::Float}, {".hdr", Storage::Float},
    {".png", Storage::Byte},  {".jpg", Storage::Byte},  {".jpeg", Storage::Byte},  {".bmp", Storage::Byte},
    {".tga", Storage::Byte},  {".ppm", Storage::Byte},
};

std::string lowerExtension(const fs::path& file) {
    std::string e = file.extension().string();
    for (char& c : e)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

const FormatInfo* findFormat(const fs::path& file) {
    const std::string e = lowerExtension(file);
    for (const FormatInfo& f : kFormats)
        if (e == f.ext) return &f;
    return nullptr;
}

const FormatInfo& requireFormat(const fs::path& file) {
    const FormatInfo* f = findFormat(file);
    if (!f) {
        std::string allowed;
        for (const FormatInfo& k : kFormats) {
            if (!allowed.empty()) allowed += ' ';
            allowed += k.ext;
        }
        fail(file.string() + ": unknown image extension '" + file.extension().string() +
             "' (allowed: " + allowed + ")");
    }
    return *f;
}

// The file descriptor of the temporary file, closed on every path out.
struct FileHandle {
    int fd = -1;
    ~FileHandle() {
        if (fd >= 0) ::close(fd);
    }
};

void writeImageNow(const Image& image, const fs::path& target, const fs::path& tmp,
                   const std::vector<std::string>& objectNames) {
    const FormatInfo& fmt = requireFormat(target);
    const int nc = int(image.channels.size());
    SD_CHECK(nc > 0 && image.width > 0 && image.height > 0);
    SD_CHECK(image.pixels.size() == size_t(image.width) * size_t(image.height) * size_t(nc));
    // The temporary file is made first (so an unwritable folder fails before the encoding), the
    // image is encoded into memory, and the bytes are written here with every write(2) checked:
    // OIIO's writers (libpng's fwrite among them) do not report a write that fails part-way, and
    // would leave a truncated file to be renamed over the target.
    FileHandle file;
    file.fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (file.fd < 0) failEnvironment(target.string() + ": cannot write image: " + std::strerror(errno));
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(tmp.string());
    if (!out)
        failEnvironment(target.string() +
                        ": cannot create an image writer: " + takeOiioError<OIIO::ImageOutput>(nullptr));
    if (!out->supports("ioproxy") || !out->set_ioproxy(&memory))
        failEnvironment(target.string() + ": the " + out->format_name() + " writer cannot encode into memory");
    const OIIO::TypeDesc type = fmt.storage == Storage::Float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(image.width, image.height, nc, type);
    spec.channelnames = image.channels;
    spec.alpha_channel = image.channelIndex("A");
    spec.z_channel = -1; // depth.Z is a layer of its own, not the deep/Z channel of the file
    if (lowerExtension(target) == ".exr") {
        spec.attribute("compression", "zip"); // lossless
        if (!objectNames.empty()) spec.attribute(kObjectNamesAttribute, nlohmann::json(objectNames).dump());
    }
    if (fmt.storage == Storage::Byte) spec.attribute("oiio:ColorSpace", "sRGB");
    // Our colour is never premultiplied by alpha: keep OIIO from dividing it on the way out.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(tmp.string(), spec)) {
        std::string msg = takeOiioError(out.get());
        failEnvironment(target.string() + ": cannot write image: " + msg);
    }
    bool ok;
    if (fmt.storage == Storage::Float) {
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
    writeAllBytes(file.fd, encoded.data(), encoded.size(), target);
    const int fd = file.fd;
    file.fd = -1;
    if (::close(fd) != 0) failEnvironment(target.string() + ": cannot write image: " + std::strerror(errno));
}

// The non-EXR encoding of one layer: three channels, ready for writeImage.
Image encodedLayer(const Frame& f, const std::string& aov, Storage storage) {
    checkFrame(f);
    Image img;
    img.width = f.width;
    img.height = f.height;
    img.channels = {"R", "G", "B"};
    const size_t n = f.pixelCount();
    img.pixels.resize(n * 3);
    const bool bytes = storage == Storage::Byte;
    float maxDepth = 0.0f;
    uint32_t maxId = 0;
    for (size_t i = 0; i < n; ++i) {
        if (std::isfinite(f.depth[i])) maxDepth = std::max(maxDepth, f.depth[i]);
        maxId = std::max(maxId, f.object[i]);
    }
    auto put = [&img](size_t i, glm::vec3 v) {
        img.pixels[3 * i] = v.x;
        img.pixels[3 * i + 1] = v.y;
        img.pixels[3 * i + 2] = v.z;
    };
    auto colour = [bytes](glm::vec3 v) {
        if (!bytes) return v; // float formats: linear, as computed
        return glm::vec3(linearToSrgb(v.x), linearToSrgb(v.y), linearToSrgb(v.z));
    };
    for (size_t i = 0; i < n; ++i) {
        if (aov == "color")
            put(i, colour(glm::vec3(f.color[i])));
        else if (aov == "ambient")
            put(i, colour(f.ambient[i]));
        else if (aov == "diffuse")
            put(i, colour(f.diffuse[i]));
        else if (aov == "specular")
            put(i, colour(f.specular[i]));
        else if (aov == "emission")
            put(i, colour(f.emission[i]));
        else if (aov == "normal")
            put(i, bytes ? f.normal[i] * 0.5f + 0.5f : f.normal[i]);
        else if (aov == "depth") {
            float d = bytes ? (maxDepth > 0.0f ? f.depth[i] / maxDepth : 0.0f) : f.depth[i];
            put(i, glm::vec3(d));
        } else if (aov == "object") {
            float o = bytes ? (maxId > 0 ? float(f.object[i]) / float(maxId) : 0.0f) : float(f.object[i]);
            put(i, glm::vec3(o));
        } else if (aov == "uv")
            put(i, glm::vec3(f.uv[i], 0.0f));
        else
            SD_CHECK(false && "unknown AOV");
    }
    img.linear = !bytes;
    return img;
}

} // namespace

Image frameLayer(const Frame& frame, const std::string& aov) {
    if (!isAov(aov)) fail("unknown AOV '" + aov + "' (allowed: " + allowedAovs() + ")");
    return layersImage(frame, {aov});
}

Image frameAllLayers(const Frame& frame) {
    return layersImage(frame, aovNames());
}

void checkImageOutputName(const fs::path& file) { requireFormat(file); }

void writeImage(const Image& image, const fs::path& file, const std::vector<std::string>& objectNames) {
    requireFormat(file); // before touching the file system
    writeAtomically(file, [&](const fs::path& tmp) { writeImageNow(image, file, tmp, objectNames); });
}

void writeImage(const Image& image, const fs::path& file) { writeImage(image, file, {}); }

void writeFrame(const Frame& frame, const fs::path& file, const std::optional<std::string>& aov,
                const std::vector<std::string>& objectNames) {
    const FormatInfo& fmt = requireFormat(file);
    if (aov && !isAov(*aov))
        fail(file.string() + ": unknown AOV '" + *aov + "' (allowed: " + allowedAovs() + ")");
    if (lowerExtension(file) == ".exr") {
        writeImage(aov ? frameLayer(frame, *aov) : frameAllLayers(frame), file, objectNames);
        return;
    }
    writeImage(encodedLayer(frame, aov.value_or("color"), fmt.storage), file);
}

void writeFrame(const Frame& frame, const fs::path& file, const std::optional<std::string>& aov) {
    writeFrame(frame, file, aov, {});
}

std::string printableName(const std::string& name) {
    std::string out;
    for (char c : name) {
        const unsigned char u = static_cast<unsigned char>(c);
        if (u < 0x20 || u == 0x7f) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", u);
            out += buf;
        } else if (c == '\\') {
            out += "\\\\";
        } else {
            out.push_back(c);
        }
    }
    return out;
}

std::vector<std::string> objectNames(const Scene& scene) {
    std::vector<std::string> names;
    for (const Object& o : scene.objects)
        names.push_back(o.shape == Shape::Mesh && !o.source.empty() ? fs::path(o.source).stem().string() : toString(o.shape));
    for (size_t i = 0; i < names.size(); ++i) {
        if (std::count(names.begin(), names.end(), names[i]) < 2) continue;
        const std::string shared = names[i];
        for (size_t j = i; j < names.size(); ++j)
            if (names[j] == shared) names[j].append(1, '#').append(std::to_string(j + 1));
    }
    return names;
}

Image readImage(const fs::path& file, const ChannelSelector& select) {
    std::vector<std::string> unused;
    return readImage(file, select, unused);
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

std::string whyNotFound(const fs::path& file) {
    std::error_code ec;
    if (!fs::is_symlink(fs::symlink_status(file, ec))) {
        // A loop in a folder on the way (a/b with a -> a) is ELOOP too.
        (void)fs::status(file, ec);
        return ec == std::errc::too_many_symbolic_link_levels ? "a symbolic link loop (ELOOP) in its path"
                                                                      : "no such file";
    }
    (void)fs::status(file, ec);
    if (ec == std::errc::too_many_symbolic_link_levels) return "a symbolic link loop (ELOOP)";
    fs::path target = fs::read_symlink(file, ec);
    return "a symbolic link to a missing file ('" + target.string() + "')";
}

} // namespace core
