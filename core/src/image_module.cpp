// Loading the image module on first use (image_module.h).
#include "image_module.h"

#include <algorithm>
#include <cstring>
#include <fstream>

#include <dlfcn.h>
#include <elf.h>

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

// Why `file` cannot be a shared object for this process ("" when it can be): the loader maps a
// truncated one and the process then dies of SIGBUS on the first page past its end, so the ELF
// header, the program headers and every loaded segment are checked against the file's size, and
// the class and machine against libshadediff_core.so's own (`self`).
std::string elfProblem(const std::filesystem::path& file, const std::filesystem::path& self) {
    auto header = [](const std::filesystem::path& f, Elf64_Ehdr& h) {
        std::ifstream in(f, std::ios::binary);
        return bool(in.read(reinterpret_cast<char*>(&h), sizeof h));
    };
    Elf64_Ehdr h{}, mine{};
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) return ""; // missing or not a file: the loader's own message says which
    if (!header(file, h) || std::memcmp(h.e_ident, ELFMAG, SELFMAG) != 0) return "it is not a shared library (no ELF header)";
    if (header(self, mine) && (h.e_ident[EI_CLASS] != mine.e_ident[EI_CLASS] || h.e_machine != mine.e_machine))
        return "it was built for another kind of machine (ELF class " + std::to_string(h.e_ident[EI_CLASS]) +
               ", machine " + std::to_string(h.e_machine) + "; this program's: " +
               std::to_string(mine.e_ident[EI_CLASS]) + ", " + std::to_string(mine.e_machine) + ")";
    if (h.e_ident[EI_CLASS] != ELFCLASS64 || h.e_phentsize != sizeof(Elf64_Phdr)) return "";
    const std::string truncated = "it is truncated (" + std::to_string(size) + " bytes)";
    if (h.e_phoff + uint64_t(h.e_phnum) * sizeof(Elf64_Phdr) > size) return truncated;
    if (h.e_shoff + uint64_t(h.e_shnum) * h.e_shentsize > size) return truncated;
    std::ifstream in(file, std::ios::binary);
    in.seekg(std::streamoff(h.e_phoff));
    for (int i = 0; i < h.e_phnum; ++i) {
        Elf64_Phdr ph{};
        if (!in.read(reinterpret_cast<char*>(&ph), sizeof ph)) return truncated;
        if (ph.p_type == PT_LOAD && ph.p_offset + ph.p_filesz > size) return truncated;
    }
    return "";
}

Loaded load() {
    Loaded r;
    std::filesystem::path dir;
    Dl_info info{};
    if (::dladdr(&kAnchor, &info) != 0 && info.dli_fname && *info.dli_fname)
        dir = std::filesystem::path(info.dli_fname).parent_path().lexically_normal(); // no "bin/../lib"
    const std::filesystem::path file = dir / SHADEDIFF_IMAGE_MODULE;
    const std::string cannot = "cannot load the image module " + file.string() + " (OpenImageIO): ";
    if (std::string why = elfProblem(file, info.dli_fname ? info.dli_fname : ""); !why.empty()) {
        r.error = cannot + why;
        return r;
    }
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
    if (!table) {
        r.error = cannot + "its entry point " + kImageModuleEntry + " returned no table";
        return r;
    }
    if (table->version != kImageModuleVersion) {
        r.error = cannot + "it was built for another version of libshadediff_core.so (table version " +
                  std::to_string(table->version) + ", expected " + std::to_string(kImageModuleVersion) + ")";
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
