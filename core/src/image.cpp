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

#include "core/error.h"
#include "core/scene.h"
#include "core/texture.h"
#include "core/output_file.h"
#include "image_module.h"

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
    const detail::ImageModule& module = detail::imageModule(target);
    // The temporary file is made first (so an unwritable folder fails before the encoding), the
    // image is encoded into memory by the image module, and the bytes are written here with every
    // write(2) checked: OIIO's writers (libpng's fwrite among them) do not report a write that
    // fails part-way, and would leave a truncated file to be renamed over the target.
    FileHandle file;
    file.fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (file.fd < 0) failEnvironment(target.string() + ": cannot write image: " + std::strerror(errno));
    const std::vector<unsigned char> encoded = module.encodeImage(
        image, target, tmp, fmt.storage == Storage::Float, lowerExtension(target) == ".exr", objectNames);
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
    return detail::imageModule(file).readImage(file, select, objectNames, namesProblem);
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
