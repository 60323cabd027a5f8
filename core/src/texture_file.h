#pragma once
// The size a texture file's header gives, read before its texels (core-internal): the scene
// loader counts texture memory with it before anything is allocated (docs/scene-format.md "Limits").
#include <filesystem>
#include <optional>

#include <glm/vec2.hpp>

namespace core::detail {

// Width and height from the header; nullopt when the file does not open as an image (reading it
// then gives the real error).
std::optional<glm::ivec2> textureFileSize(const std::filesystem::path& file);

} // namespace core::detail
