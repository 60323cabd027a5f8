#pragma once
// The hand-over to other renderers (docs/external.md): the resolved scene as versioned JSON
// (`info --json`, schema docs/schema/scene-info-v1.schema.json) and the world-space triangles both
// renderers draw, exported as OBJ + MTL or glTF 2.0 (`export`).
#include <filesystem>
#include <string>

#include "core/scene.h"

namespace pipeline {

inline constexpr int kSceneInfoVersion = 1; // "version" in the JSON; bumped on any incompatible change

// The fully resolved scene as JSON text (pretty-printed, ending in a newline). Numbers are the
// float32 values the renderers use, printed so that they read back exactly; matrices are arrays of
// 16 (or 9) numbers in column-major order, as glm and OpenGL store them.
std::string sceneInfoJson(const core::Scene& scene);

// Writes the scene's triangles to `file` by its extension: `.obj` (with FILE.mtl beside it, and
// each checker texture as FILE-texN.exr), `.gltf` (JSON with its buffer embedded) or `.glb`. All
// files are written atomically and together. Errors: another extension, or an output that is an
// input (exit 2); a folder that cannot be written (exit 3).
void exportScene(const core::Scene& scene, const std::filesystem::path& file);

} // namespace pipeline
