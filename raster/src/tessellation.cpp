// The viewer's + and - keys: generated shapes tessellated again from their kept parameters.
#include "tessellation.h"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <utility>

#include "core/mesh.h"
#include "core/shapes.h"

namespace gl::detail {
namespace {

// n scaled by 2^level, within [lo, core::kMaxTessellation].
int scaled(int n, int level, long lo) {
    long v = long(n);
    v = level >= 0 ? v << level : v >> -level;
    return int(std::clamp(v, lo, long(core::kMaxTessellation)));
}

// The object's shape parameters with its tessellation at a level; nothing for quads and meshes.
std::optional<core::ShapeParams> at(const core::Object& o, int level) {
    core::ShapeParams p = o.params;
    switch (o.shape) {
    case core::Shape::Sphere:
        p.segments = scaled(p.segments, level, 3);
        p.rings = scaled(p.rings, level, 2);
        return p;
    case core::Shape::Torus:
        p.segments = scaled(p.segments, level, 3);
        p.rings = scaled(p.rings, level, 3);
        return p;
    case core::Shape::Cylinder:
        p.segments = scaled(p.segments, level, 3);
        p.rings = scaled(p.rings, level, 1);
        return p;
    case core::Shape::Plane:
        p.planeSubdivisions = {scaled(p.planeSubdivisions.x, level, 1), scaled(p.planeSubdivisions.y, level, 1)};
        return p;
    case core::Shape::Cube:
        p.subdivisions = scaled(p.subdivisions, level, 1);
        return p;
    case core::Shape::Quad:
    case core::Shape::Mesh:
        break;
    }
    return std::nullopt;
}

} // namespace

bool hasGeneratedShapes(const core::Scene& scene) {
    for (const core::Object& o : scene.objects)
        if (at(o, 0)) return true;
    return false;
}

size_t triangleCountAt(const core::Scene& scene, int level) {
    size_t n = 0;
    for (const core::Object& o : scene.objects) {
        std::optional<core::ShapeParams> p = at(o, level);
        n += p ? core::shapeTriangles(o.shape, *p) : o.mesh.triangleCount();
    }
    return n;
}

void retessellate(core::Scene& scene, int level) {
    if (level == 0) return;
    for (core::Object& o : scene.objects) {
        std::optional<core::ShapeParams> p = at(o, level);
        if (!p) continue;
        core::Mesh m = core::makeShape(o.shape, *p);
        // A generated shape has one material for all its triangles (the loader's rule).
        uint32_t material = o.mesh.materials.empty() ? 0 : o.mesh.materials[0];
        m.materials.assign(m.triangleCount(), material);
        core::transformMesh(m, o.worldFromObject);
        o.mesh = std::move(m);
    }
}

} // namespace gl::detail
