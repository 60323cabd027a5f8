#pragma once
// The limits on render settings and the one check of each, called by the CLI, the pipeline, the
// Python module and both renderers: each rule and its message is written here once. Every check
// throws core::Error (exit 2) whose message starts with `what`, the setting as the caller names it.
#include <string>
#include <string_view>

namespace core {

inline constexpr int kMaxSpp = 1024; // samples per pixel, a perfect square (stratified)
inline constexpr int kMaxMsaa = 64;  // rasterizer samples per pixel (a GL implementation may take fewer)

// spp: a perfect square from 1 to kMaxSpp ("--spp 3: must be a perfect square from 1 to 1024 ...").
void checkSpp(long long spp, std::string_view what = "--spp");
// One side of the image (--width, --height): 1 .. kMaxImageSize.
void checkImageSide(long long pixels, std::string_view what);
// Both sides ("image size 0x5: width and height must be from 1 to 16384").
void checkImageSize(long long width, long long height, std::string_view what = "image size");
// msaa: 1 .. kMaxMsaa.
void checkMsaa(long long msaa, std::string_view what = "--msaa");
// An AOV layer name, one of core::aovNames() (core/image.h); the message lists them.
void checkAovName(const std::string& name, std::string_view what = "--aov");

} // namespace core
