#pragma once
// The limits on render settings and the one check of each, called by the CLI, the pipeline, the
// Python module and both renderers: each rule and its message is written here once. Every check
// throws core::Error (exit 2) whose message starts with `what`, the setting as the caller spells
// it: the option for the command line ("--spp"), the keyword for Python ("spp"). A renderer that
// checks its own options (the last line of defence behind its callers) names the RenderOptions
// field, the defaults below.
#include <string>
#include <string_view>

namespace core {

inline constexpr int kMaxSpp = 1024; // samples per pixel, a perfect square (stratified)
inline constexpr int kMaxMsaa = 64;  // rasterizer samples per pixel (a GL implementation may take fewer)

// "WHAT 3: must be a perfect square from 1 to 1024 (1, 4, 9, ...)"
void checkSpp(long long spp, std::string_view what = "spp");
// One side of the image: "WHAT 0: must be from 1 to 16384" (WHAT: --width, height, ...).
void checkImageSide(long long pixels, std::string_view what);
// Both sides of an image that came as a pair (a scene, an array):
// "WHAT 0x5: width and height must be from 1 to 16384".
void checkImageSize(long long width, long long height, std::string_view what = "image size");
// "WHAT 0: must be from 1 to 64"
void checkMsaa(long long msaa, std::string_view what = "msaa");
// Worker threads, 0 meaning all: "WHAT -1: must be >= 0 (0: all hardware threads)"
void checkThreads(long long threads, std::string_view what = "threads");
// An AOV layer name, one of core::aovNames() (core/image.h):
// "WHAT 'x': unknown layer (allowed: color, ambient, ...)"
void checkAovName(const std::string& name, std::string_view what = "aov");

} // namespace core
