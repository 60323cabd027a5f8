#pragma once
// The viewer's + and - keys: the scene's generated shapes tessellated again with their segments,
// rings and subdivisions scaled by a power of two, from the parameters core::Object keeps.
#include <cstddef>

#include "core/scene.h"

namespace gl::detail {

// The tessellation level + and - step through: each generated shape's segments, rings and
// subdivisions n become n * 2^level (level < 0: n / 2^-level, rounded down), clamped to the
// shape's minimum and to core::kMaxTessellation.
constexpr int kMaxTessellationLevel = 4;
// The most triangles + may make the scene hold (a + beyond it is refused, the HUD says so).
constexpr size_t kMaxViewerTriangles = size_t(1) << 22;

// Whether `scene` holds a generated shape + and - act on (not only quads and meshes).
bool hasGeneratedShapes(const core::Scene& scene);
// The triangles `scene` would hold with its generated shapes at `level` (meshes and quads as they are).
size_t triangleCountAt(const core::Scene& scene, int level);
// Rebuilds every sphere, plane, cube, torus and cylinder of `scene` at `level` (in object space,
// then through the object's worldFromObject, with the object's material); level 0 changes nothing.
void retessellate(core::Scene& scene, int level);

} // namespace gl::detail
