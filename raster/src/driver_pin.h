#pragma once
// raster-internal: keeps the GL driver loaded in sanitizer builds (see below).
#include <dlfcn.h>
#include <link.h>

#include <cstring>
#include <string>
#include <vector>

namespace gl::detail {

#if defined(__SANITIZE_ADDRESS__)
#define SHADEDIFF_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SHADEDIFF_ASAN 1
#endif
#endif

// Sanitizer builds only: call once a context exists, to keep the GL driver's DRI module
// (swrast_dri.so for llvmpipe) loaded until exit. glfwTerminate closes the X display and GLX then
// dlcloses the driver with two of its allocations still held; LeakSanitizer, checking after that,
// reports them with an unmapped module in the stack that no suppression can name. Pinned (one
// more reference from dlopen(RTLD_NOLOAD | RTLD_NODELETE), never released), the driver's globals
// stay mapped, the blocks stay reachable and nothing is reported. Release builds are unchanged.
inline void pinDriverModulesForSanitizers() {
#ifdef SHADEDIFF_ASAN
    std::vector<std::string> names;
    dl_iterate_phdr(
        [](dl_phdr_info* info, size_t, void* out) -> int {
            if (info->dlpi_name && std::strstr(info->dlpi_name, "_dri.so"))
                static_cast<std::vector<std::string>*>(out)->push_back(info->dlpi_name);
            return 0;
        },
        &names);
    for (const std::string& name : names) dlopen(name.c_str(), RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
#endif
}

} // namespace gl::detail
