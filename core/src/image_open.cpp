// Opening images from a checked descriptor (image_open.h).
#include "image_open.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <mutex>
#include <vector>

#include <unistd.h>

#include "core/scene.h"

namespace core::detail {

namespace {

// OpenImageIO 2.4's readers that take an IOProxy (checked: each reads from the proxy and opens
// no file by name), in the order tried after the extension's own reader.
const char* const kProxyReaders[] = {"openexr", "png", "jpeg", "tiff", "hdr", "pnm", "bmp", "targa", "gif"};

std::string oneLine(std::string msg) {
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    while (!msg.empty() && msg.back() == ' ') msg.pop_back();
    return msg;
}

// Opens with `reader` through the proxy; false (and the reader's message) when it cannot.
bool tryReader(std::unique_ptr<OIIO::ImageInput>& in, OIIO::Filesystem::IOFile& proxy, const std::string& name,
               const OIIO::ImageSpec& config, std::string& error) {
    if (!in || !in->supports("ioproxy")) return false;
    proxy.seek(0);
    if (!in->set_ioproxy(&proxy)) return false;
    OIIO::ImageSpec spec;
    if (in->open(name, spec, config)) return true;
    std::string msg = oneLine(in->geterror());
    if (error.empty()) error = msg.empty() ? oneLine(OIIO::geterror()) : msg;
    in.reset();
    return false;
}

// The sizes an OpenEXR header claims, checked against the file before OpenEXR reads it: OpenEXR
// 3.1 allocates and clears whatever an attribute claims (a 600-byte file claiming a 300 MB string
// took 40 s and 2 GB), so an attribute that claims more bytes than the file still holds is
// refused here. Layout (OpenEXR file format): magic, version word, then each part's header as a
// list of (name NUL, type NUL, int32 size, value) ended by a NUL byte; a multi-part file ends its
// list of headers with one more NUL. "" when the file is no EXR or its headers hold together.
std::string checkExrHeaders(InputFile& file) {
    const int fd = ::fileno(file.stream());
    const uint64_t size = file.size();
    std::vector<unsigned char> bytes(size_t(std::min<uint64_t>(size, 1 << 20)));
    const ssize_t got = ::pread(fd, bytes.data(), bytes.size(), 0);
    if (got < 8) return "";
    bytes.resize(size_t(got));
    if (bytes[0] != 0x76 || bytes[1] != 0x2f || bytes[2] != 0x31 || bytes[3] != 0x01) return "";
    const bool multipart = (bytes[5] & 0x10) != 0; // version word bit 12
    size_t at = 8;
    auto cString = [&](std::string& out) {
        size_t end = at;
        while (end < bytes.size() && bytes[end] != 0 && end - at < 256) ++end;
        if (end >= bytes.size() || bytes[end] != 0) return false;
        out.assign(reinterpret_cast<const char*>(&bytes[at]), end - at);
        for (char& c : out)
            if (!std::isprint((unsigned char)c)) c = '?'; // named in a one-line message
        at = end + 1;
        return true;
    };
    for (int part = 0;; ++part) {
        if (at >= bytes.size()) return "EXR header ends before its end marker";
        if (bytes[at] == 0) { // the end of one header's attributes, or of the list of headers
            ++at;
            if (!multipart || part > 0) return "";
            continue;
        }
        for (;;) {
            if (at >= bytes.size()) return "EXR header ends before its end marker";
            if (bytes[at] == 0) break;
            std::string name, type;
            if (!cString(name) || !cString(type)) return "EXR header attribute name or type not terminated";
            if (at + 4 > bytes.size()) return "EXR header attribute '" + name + "' has no size";
            const uint32_t claimed = uint32_t(bytes[at]) | uint32_t(bytes[at + 1]) << 8 |
                                     uint32_t(bytes[at + 2]) << 16 | uint32_t(bytes[at + 3]) << 24;
            at += 4;
            const uint64_t left = size - at;
            if (int32_t(claimed) < 0 || claimed > left)
                return "EXR header attribute '" + name + "' claims " + std::to_string(int32_t(claimed)) +
                       " bytes, the file holds " + std::to_string(left) + " more";
            at += claimed;
            if (at > bytes.size()) return ""; // a header over 1 MiB: OpenEXR's own checks from here
        }
        ++at;
        if (!multipart) return "";
    }
}

// A header that claims far more pixels than its file could hold under any compression its format
// has. The densest codings read here stay under about 1,000 stored bytes per file byte (zlib's
// limit is 1,032; a JPEG spends at least a bit per 8 x 8 block; RLE and LZW less), so 4,096
// leaves room; OpenEXR is left to its own checks (its offset table must be in the file, and a
// missing chunk is an error). Claims under 16 MiB of pixels cost little and are not judged.
// "" when the size is plausible.
std::string implausibleSize(double width, double height, int channels, double bytesPerSample, uint64_t fileBytes,
                            const std::string& format) {
    constexpr double kMaxExpansion = 4096, kJudgedBytes = 16 << 20;
    // Past the largest image or texture read, the caller's refusal names that limit instead.
    if (width > std::max(kMaxImageSize, kMaxTextureSize) || height > std::max(kMaxImageSize, kMaxTextureSize)) return "";
    const double stored = width * height * double(std::max(0, channels)) * bytesPerSample;
    if (stored <= kJudgedBytes || stored <= kMaxExpansion * double(fileBytes)) return "";
    return "its header claims " + std::to_string(uint64_t(width)) + " x " + std::to_string(uint64_t(height)) + " x " +
           std::to_string(channels) + " channels (" + std::to_string(uint64_t(stored / (1 << 20))) +
           " MiB of pixels) in a file of " + std::to_string(fileBytes) + " bytes, more than any " + format +
           " compression holds: a truncated file or a decompression bomb";
}

// The same check for a JPEG, from its frame header, before libjpeg sees the file: opening a
// progressive JPEG decodes all of it, and libjpeg pads a truncated one with grey without an error
// (a 3 KB file claiming 16384 x 16384 decoded for minutes into 13 GB). "" when it is no JPEG.
std::string implausibleJpeg(InputFile& file) {
    unsigned char bytes[1 << 16];
    const ssize_t got = ::pread(::fileno(file.stream()), bytes, sizeof bytes, 0);
    if (got < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8) return "";
    for (ssize_t at = 2; at + 4 <= got;) {
        if (bytes[at] != 0xFF) return ""; // not at a marker: let libjpeg say what is wrong
        const unsigned char marker = bytes[at + 1];
        if (marker == 0xFF) { ++at; continue; } // fill byte
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) { at += 2; continue; }
        const int length = bytes[at + 2] << 8 | bytes[at + 3];
        const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (frame && at + 10 <= got) {
            const int height = bytes[at + 5] << 8 | bytes[at + 6], width = bytes[at + 7] << 8 | bytes[at + 8];
            return implausibleSize(width, height, bytes[at + 9], 1, file.size(), "jpeg");
        }
        if (length < 2) return "";
        at += 2 + length;
    }
    return "";
}

// The reader of the file's extension, then every other reader that takes an IOProxy.
OpenedImage openAnyReader(InputFile& file, const OIIO::ImageSpec& config, std::string& error) {
    OpenedImage r;
    error = checkExrHeaders(file);
    if (!error.empty()) return r;
    r.proxy = std::make_unique<OIIO::Filesystem::IOFile>(file.stream(), OIIO::Filesystem::IOProxy::Read);
    const std::string name = file.path().string();
    std::string ext = file.path().extension().string();
    if (!ext.empty()) ext.erase(0, 1);
    for (char& c : ext) c = char(std::tolower((unsigned char)c));
    std::string first;
    if (!ext.empty()) {
        r.input = OIIO::ImageInput::create(ext, false);
        if (r.input) {
            first = r.input->format_name();
            if (!r.input->supports("ioproxy"))
                error = std::string("the ") + first + " reader cannot read from an open file (formats read: exr, png, "
                        "jpg, tif, hdr, ppm, bmp, tga, gif)";
            if (tryReader(r.input, *r.proxy, name, config, error)) return r;
        }
        OIIO::geterror(); // "no reader for this extension" stays ours to report
    }
    for (const char* reader : kProxyReaders) {
        if (first == reader) continue;
        r.input = OIIO::ImageInput::create(reader, false);
        std::string ignored; // the extension's reader's message is the one that explains
        if (tryReader(r.input, *r.proxy, name, config, error.empty() ? error : ignored)) return r;
        OIIO::geterror();
    }
    if (error.empty()) error = "not an image file of a format shadediff reads (" + (ext.empty() ? std::string("no extension") : "." + ext) + ")";
    r.input.reset();
    return r;
}

} // namespace

OpenedImage openImage(InputFile& file, const OIIO::ImageSpec& config, std::string& error) {
    // One open at a time: OpenImageIO 2.4's reader creation and its fallback between formats are
    // not safe while another thread opens a file (`compare` opens both images at once, and a
    // mislabelled file then opened on some runs and failed on others). Decoding stays parallel.
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    OpenedImage r;
    error = implausibleJpeg(file);
    if (!error.empty()) return r;
    r = openAnyReader(file, config, error);
    if (!r.input) return r;
    const OIIO::ImageSpec& spec = r.input->spec();
    const std::string format = r.input->format_name();
    const std::string implausible =
        format == "openexr" ? std::string()
                            : implausibleSize(spec.width, double(spec.height) * std::max(1, spec.depth), spec.nchannels,
                                              double(spec.format.size()), file.size(), format);
    if (!implausible.empty()) {
        r.input->close();
        OIIO::geterror();
        r.input.reset();
        error = implausible;
    }
    return r;
}

} // namespace core::detail
