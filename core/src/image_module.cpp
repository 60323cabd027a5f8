// Loading the image module on first use (image_module.h).
#include "image_module.h"

#include <algorithm>
#include <cstring>

#include <dlfcn.h>

#include "core/error.h"

namespace core::detail {

#ifdef SHADEDIFF_IMAGE_LINKED
// Fuzzing builds link the image code into core (core/CMakeLists.txt): there is nothing to load.
const ImageModule& imageModule(const std::filesystem::path&) { return *shadediff_image_module(); }
#else
namespace {

// An address inside libshadediff_core.so: dladdr names the file it was loaded from.
const char kAnchor = 0;

struct Loaded {
    const ImageModule* table = nullptr;
    std::string error; // why table is null: the module's path and the loader's message
};

std::string oneLine(std::string msg) {
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    return msg;
}

Loaded load() {
    Loaded r;
    std::filesystem::path dir;
    Dl_info info{};
    if (::dladdr(&kAnchor, &info) != 0 && info.dli_fname && *info.dli_fname)
        dir = std::filesystem::path(info.dli_fname).parent_path();
    const std::filesystem::path file = dir / SHADEDIFF_IMAGE_MODULE;
    const std::string cannot = "cannot load the image module " + file.string() + " (OpenImageIO): ";
    // Never closed: the table and OpenImageIO's state live until the process ends.
    void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        const char* why = ::dlerror();
        r.error = cannot + oneLine(why ? why : "unknown error");
        return r;
    }
    void* symbol = ::dlsym(handle, kImageModuleEntry);
    if (!symbol) {
        const char* why = ::dlerror();
        r.error = cannot + oneLine(why ? why : std::string("no symbol ") + kImageModuleEntry);
        return r;
    }
    const ImageModule* (*entry)();
    static_assert(sizeof entry == sizeof symbol);
    std::memcpy(&entry, &symbol, sizeof entry); // POSIX: a function's address as dlsym returns it
    const ImageModule* table = entry();
    if (!table || table->version != kImageModuleVersion) {
        r.error = cannot + "it was built for another version of libshadediff_core.so (table version " +
                  std::to_string(table ? table->version : -1) + ", expected " + std::to_string(kImageModuleVersion) + ")";
        return r;
    }
    r.table = table;
    return r;
}

} // namespace

const ImageModule& imageModule(const std::filesystem::path& file) {
    static const Loaded loaded = load(); // once, thread-safe; a failure is not retried
    if (!loaded.table) failEnvironment(file.string() + ": " + loaded.error);
    return *loaded.table;
}
#endif

} // namespace core::detail
