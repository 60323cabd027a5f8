#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace core {

void checkFailed(const char* expr, const char* file, int line) {
    std::fprintf(stderr, "shadediff: internal error: check '%s' failed at %s:%d\n", expr, file, line);
    std::abort();
}

} // namespace core
