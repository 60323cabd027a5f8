// The render-setting checks of core/limits.h: one rule, one message each.
#include "core/limits.h"

#include "core/error.h"
#include "core/image.h"
#include "core/scene.h"

#include <algorithm>
#include <cmath>

namespace core {

void checkSpp(long long spp, std::string_view what) {
    const long long root = std::llround(std::sqrt(double(std::max(spp, 0LL))));
    if (spp < 1 || spp > kMaxSpp || root * root != spp)
        fail(std::string(what) + " " + std::to_string(spp) + ": must be a perfect square from 1 to " +
             std::to_string(kMaxSpp) + " (1, 4, 9, ...)");
}

void checkImageSide(long long pixels, std::string_view what) {
    if (pixels < 1 || pixels > kMaxImageSize)
        fail(std::string(what) + " " + std::to_string(pixels) + ": must be from 1 to " + std::to_string(kMaxImageSize));
}

void checkImageSize(long long width, long long height, std::string_view what) {
    if (width < 1 || height < 1 || width > kMaxImageSize || height > kMaxImageSize)
        fail(std::string(what) + " " + std::to_string(width) + "x" + std::to_string(height) +
             ": width and height must be from 1 to " + std::to_string(kMaxImageSize));
}

void checkMsaa(long long msaa, std::string_view what) {
    if (msaa < 1 || msaa > kMaxMsaa)
        fail(std::string(what) + " " + std::to_string(msaa) + ": must be from 1 to " + std::to_string(kMaxMsaa));
}

void checkThreads(long long threads, std::string_view what) {
    if (threads < 0) fail(std::string(what) + " " + std::to_string(threads) + ": must be >= 0 (0: all hardware threads)");
}

void checkAovName(const std::string& name, std::string_view what) {
    const auto& names = aovNames();
    if (std::find(names.begin(), names.end(), name) != names.end()) return;
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    fail(std::string(what) + " '" + name + "': unknown layer (allowed: " + list + ")");
}

} // namespace core
