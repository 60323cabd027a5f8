#pragma once
// OBJ + MTL loading through tinyobjloader.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "core/mesh.h"
#include "core/scene.h"

namespace core {

struct ObjLoadOptions {
    NormalMode normals = NormalMode::File;  // File uses `vn` where present, Smooth where missing
    std::optional<int> materialOverride;    // index into scene.materials; then the MTL is not needed
    size_t maxTriangles = SIZE_MAX;          // refused after the pre-scan, before tinyobjloader allocates
};

// Loads an OBJ file into one object-space mesh. Polygons are triangulated, negative indices
// resolved, `usemtl` materials appended to scene.materials (named "<obj file>:<mtl name>", with
// map_Kd textures appended to scene.textures) and referenced per triangle.
// Errors (core::Error, "FILE:LINE: what" where a line is known): an index out of range or 0, a
// non-finite number, a material used but missing from the MTL, a missing mtllib file without an
// override, a file with no faces, an unreadable file.
Mesh loadObj(const std::filesystem::path& file, Scene& scene, const ObjLoadOptions& options);

} // namespace core
