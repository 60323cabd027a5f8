// The process's allocations of 4 MiB and more (image planes, decode buffers, filter rings) asked to
// live on transparent huge pages: a 1920x1080 float plane is 8 MiB, 2,000 first-touch page faults
// at 4 KiB and 4 at 2 MiB. On a kernel whose THP mode is "madvise" (Debian's default) only memory
// marked MADV_HUGEPAGE gets them; `compare` spent about a third of its CPU time in those faults.
// Replaces the global operator new (every other allocation function of the standard library calls
// it); operator delete stays the standard one (std::free), as the memory comes from std::malloc.
// Not in sanitizer builds: AddressSanitizer's own operator new checks new/delete pairing.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#include <sys/mman.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SHADEDIFF_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SHADEDIFF_SANITIZED 1
#endif
#endif

#ifndef SHADEDIFF_SANITIZED

void* operator new(std::size_t size) {
    constexpr std::size_t kLarge = std::size_t(4) << 20, kHuge = std::size_t(2) << 20;
    for (;;) {
        if (void* p = std::malloc(size ? size : 1)) {
            if (size >= kLarge) {
                // The whole huge pages inside the block; advice only, its failure changes nothing.
                const std::uintptr_t begin = (std::uintptr_t(p) + kHuge - 1) & ~(kHuge - 1);
                const std::uintptr_t end = (std::uintptr_t(p) + size) & ~(kHuge - 1);
                if (end > begin) ::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
            }
            return p;
        }
        std::new_handler handler = std::get_new_handler();
        if (!handler) throw std::bad_alloc();
        handler();
    }
}

#endif
