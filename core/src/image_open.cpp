// Opening images from a checked descriptor (image_open.h).
#include "image_open.h"

#include <algorithm>
#include <cctype>
#include <mutex>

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

} // namespace

OpenedImage openImage(InputFile& file, const OIIO::ImageSpec& config, std::string& error) {
    // One open at a time: OpenImageIO 2.4's reader creation and its fallback between formats are
    // not safe while another thread opens a file (`compare` opens both images at once, and a
    // mislabelled file then opened on some runs and failed on others). Decoding stays parallel.
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    OpenedImage r;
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

} // namespace core::detail
