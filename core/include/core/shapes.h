#pragma once
// Procedural shapes in object space, each with texture coordinates and outward unit normals.
// Triangle counts (docs/scene-format.md):
//   sphere    2 * segments * (rings - 1)     (segments >= 3, rings >= 2; pole caps are fans)
//   plane     2 * sx * sz                    (subdivisions [sx, sz] >= 1)
//   cube      12 * n * n                     (n subdivisions per face edge >= 1)
//   torus     2 * segments * rings           (segments >= 3 around the main axis, rings >= 3 around the tube)
//   cylinder  2 * segments * (1 + rings) ... see cylinderTriangles()
//   quad      2
#include <cstddef>

#include <glm/glm.hpp>

#include "core/mesh.h"

namespace core {

// What a scene object is (scene key "shape"); every generated shape keeps its parameters
// (ShapeParams) beside its mesh, so a renderer or a sweep can read or tessellate them again.
enum class Shape { Sphere, Plane, Cube, Torus, Cylinder, Quad, Mesh };
inline constexpr Shape kAllShapes[] = {Shape::Sphere, Shape::Plane, Shape::Cube, Shape::Torus,
                                       Shape::Cylinder, Shape::Quad, Shape::Mesh};
const char* toString(Shape shape); // the scene file's name: "sphere", "plane", ..., "mesh"

// The parameters of a shape as the loader resolved them (scene keys, defaults filled in;
// docs/scene-format.md). Only the shape's own fields are meaningful.
struct ShapeParams {
    glm::vec3 center{0};                 // sphere
    float radius = 1;                    // sphere, cylinder
    int segments = 64, rings = 32;       // sphere, torus, cylinder (whose rings default to 1)
    glm::vec2 planeSize{1, 1};           // plane: width (x), depth (z)
    glm::ivec2 planeSubdivisions{1, 1};  // plane
    float size = 1;                      // cube: edge
    int subdivisions = 1;                // cube: per face edge
    float majorRadius = 1, minorRadius = 0.25f; // torus
    float height = 2;                    // cylinder
    bool caps = true;                    // cylinder
    glm::vec3 corners[4] = {{-0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}}; // quad
    glm::vec2 uvs[4] = {{0, 1}, {1, 1}, {0, 0}, {1, 0}}; // quad
    NormalMode normals = NormalMode::File; // mesh
};

// The object-space mesh of a generated shape (not Shape::Mesh), and its triangle count from the
// formulas above (0 for Shape::Mesh, whose count comes from its file).
Mesh makeShape(Shape shape, const ShapeParams& params);
size_t shapeTriangles(Shape shape, const ShapeParams& params);

// Unit sphere direction -> texture coordinates, the same formula the tessellated sphere uses at
// its vertices: s = atan2(-z, x) / (2 pi) wrapped to [0, 1), t = 1 - acos(y) / pi (t = 1 at +Y).
glm::vec2 sphereUv(const glm::vec3& unitDir);
// The torus's and cylinder's (s, t) at an object-space point, the parameterization their
// tessellations sample at the vertices (uv = (j / segments, i / rings)); for a point off the
// surface, that of the nearest surface point of the same part. Both wrapped to [0, 1) where
// periodic. torus (around +Y, major radius R): s = atan2(-z, x) / (2 pi), t = atan2(y, sqrt(x^2 +
// z^2) - R) / (2 pi) (t = 0 on the outer equator, growing upwards). Cylinder side (|y| <= h, the
// half height): s as the torus, t = (y + h) / (2 h). Cylinder cap on side +1 (top, y = h) or -1
// (bottom): (0.5 + 0.5 x / radius, 0.5 - 0.5 side z / radius), upright seen from outside.
glm::vec2 torusUv(const glm::dvec3& p, double majorRadius);
glm::vec2 cylinderSideUv(const glm::dvec3& p, double halfHeight);
glm::vec2 cylinderCapUv(const glm::dvec3& p, double radius, int side);

Mesh makeSphere(glm::vec3 center, float radius, int segments, int rings);
Mesh makePlane(glm::vec2 size, glm::ivec2 subdivisions);               // XZ plane, normal +Y, centred
Mesh makeCube(float size, int subdivisions);                             // centred, edge `size`
Mesh makeTorus(float majorRadius, float minorRadius, int segments, int rings); // around +Y
Mesh makeCylinder(float radius, float height, int segments, int rings, bool caps); // axis +Y, centred
// Four corners top-left, top-right, bottom-left, bottom-right seen from the front; triangles
// (0 2 1) and (1 2 3), all four vertices carry the front normal.
Mesh makeQuad(const glm::vec3 corners[4], const glm::vec2 uvs[4]);

size_t sphereTriangles(int segments, int rings);
size_t planeTriangles(glm::ivec2 subdivisions);
size_t cubeTriangles(int subdivisions);
size_t torusTriangles(int segments, int rings);
size_t cylinderTriangles(int segments, int rings, bool caps);

} // namespace core
