// The viewer's + and - keys: generated shapes tessellated again from their kept parameters.
#include "tessellation.h"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "core/mesh.h"
#include "core/shapes.h"

namespace gl::detail {
namespace {

// The shape's numbers under `key` (core::Object::parameters), empty when it has none.
const std::vector<double>& numbers(const core::Object& o, const char* key) {
    static const std::vector<double> none;
    for (const core::ShapeParameter& p : o.parameters)
        if (p.key == key) return p.numbers;
    return none;
}
double number(const core::Object& o, const char* key, size_t k = 0) {
    const std::vector<double>& v = numbers(o, key);
    return k < v.size() ? v[k] : 0.0;
}

// n scaled by 2^level, within [lo, core::kMaxTessellation].
int scaled(double n, int level, long lo) {
    long v = long(n);
    v = level >= 0 ? v << level : v >> -level;
    return int(std::clamp(v, lo, long(core::kMaxTessellation)));
}

// One generated shape's tessellation at a level; generated is false for quads and meshes.
struct Tessellation {
    bool generated = false;
    int a = 0, b = 0;     // segments and rings (sphere, torus, cylinder), subdivisions (cube, plane: a x b)
};

Tessellation at(const core::Object& o, int level) {
    Tessellation t;
    t.generated = true;
    if (o.shape == "sphere") {
        t.a = scaled(number(o, "segments"), level, 3);
        t.b = scaled(number(o, "rings"), level, 2);
    } else if (o.shape == "torus") {
        t.a = scaled(number(o, "segments"), level, 3);
        t.b = scaled(number(o, "rings"), level, 3);
    } else if (o.shape == "cylinder") {
        t.a = scaled(number(o, "segments"), level, 3);
        t.b = scaled(number(o, "rings"), level, 1);
    } else if (o.shape == "plane") {
        t.a = scaled(number(o, "subdivisions", 0), level, 1);
        t.b = scaled(number(o, "subdivisions", 1), level, 1);
    } else if (o.shape == "cube") {
        t.a = scaled(number(o, "subdivisions"), level, 1);
    } else {
        t.generated = false;
    }
    return t;
}

bool caps(const core::Object& o) { return number(o, "caps") != 0; }

} // namespace

bool hasGeneratedShapes(const core::Scene& scene) {
    for (const core::Object& o : scene.objects)
        if (at(o, 0).generated) return true;
    return false;
}

size_t triangleCountAt(const core::Scene& scene, int level) {
    size_t n = 0;
    for (const core::Object& o : scene.objects) {
        Tessellation t = at(o, level);
        if (!t.generated) n += o.mesh.triangleCount();
        else if (o.shape == "sphere") n += core::sphereTriangles(t.a, t.b);
        else if (o.shape == "torus") n += core::torusTriangles(t.a, t.b);
        else if (o.shape == "cylinder") n += core::cylinderTriangles(t.a, t.b, caps(o));
        else if (o.shape == "plane") n += core::planeTriangles({t.a, t.b});
        else n += core::cubeTriangles(t.a);
    }
    return n;
}

void retessellate(core::Scene& scene, int level) {
    if (level == 0) return;
    for (core::Object& o : scene.objects) {
        Tessellation t = at(o, level);
        if (!t.generated) continue;
        core::Mesh m;
        if (o.shape == "sphere") {
            glm::vec3 c(number(o, "center", 0), number(o, "center", 1), number(o, "center", 2));
            m = core::makeSphere(c, float(number(o, "radius")), t.a, t.b);
        } else if (o.shape == "torus") {
            m = core::makeTorus(float(number(o, "major_radius")), float(number(o, "minor_radius")), t.a, t.b);
        } else if (o.shape == "cylinder") {
            m = core::makeCylinder(float(number(o, "radius")), float(number(o, "height")), t.a, t.b, caps(o));
        } else if (o.shape == "plane") {
            m = core::makePlane({float(number(o, "size", 0)), float(number(o, "size", 1))}, {t.a, t.b});
        } else {
            m = core::makeCube(float(number(o, "size")), t.a);
        }
        // A generated shape has one material for all its triangles (the loader's rule).
        uint32_t material = o.mesh.materials.empty() ? 0 : o.mesh.materials[0];
        m.materials.assign(m.triangleCount(), material);
        core::transformMesh(m, o.worldFromObject);
        o.mesh = std::move(m);
    }
}

} // namespace gl::detail
