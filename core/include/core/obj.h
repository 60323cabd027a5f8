#pragma once
// OBJ + MTL loading through tinyobjloader: what the files hold, for the scene loader to merge.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "core/material.h"
#include "core/mesh.h"
#include "core/texture.h"

namespace core {

struct ObjLoadOptions {
    NormalMode normals = NormalMode::File;  // File uses `vn` where present, Smooth where missing
    bool useMtl = true;                      // false: the object names its material, the MTL is not needed
    size_t maxTriangles = SIZE_MAX;          // refused after the pre-scan, before tinyobjloader allocates
};

// An OBJ file as read: its object-space mesh, whose per-triangle materials index `materials`
// (in first-use order; one named kDefaultMaterialName for faces before any `usemtl`, all 0 when
// useMtl is false), the materials' map_Kd textures (Material::texture indexes `textures`), and
// every file read (the OBJ, its MTL and map_Kd files).
struct ObjData {
    Mesh mesh;
    std::vector<Material> materials;   // named "<obj file>:<mtl name>"
    std::vector<Texture> textures;
    std::vector<std::filesystem::path> inputs;
};

// Loads an OBJ file. Polygons are triangulated, negative indices resolved.
// Errors (core::Error, "FILE:LINE: what" where a line is known): an index out of range or 0, a
// non-finite number, a material used but missing from the MTL, a missing mtllib file when useMtl,
// a file with no faces, an unreadable file.
ObjData loadObj(const std::filesystem::path& file, const ObjLoadOptions& options);

} // namespace core
