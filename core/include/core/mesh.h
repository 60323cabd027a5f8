#pragma once
// World-space triangle meshes: the plain data both renderers consume as they are.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace core {

// Indexed triangles with per-vertex attributes (all arrays of one vertex count) and per-triangle
// data. Triangles are counter-clockwise seen from their front side: Ng = (p1 - p0) x (p2 - p0).
struct Mesh {
    std::vector<glm::vec3> positions;  // world space
    std::vector<glm::vec3> normals;    // world space, unit: the vertex (shading) normals
    std::vector<glm::vec2> uvs;        // texture coordinates (s, t)
    std::vector<glm::uvec3> triangles; // indices into the vertex arrays
    std::vector<uint32_t> materials;   // per triangle: index into Scene::materials
    std::vector<glm::vec3> faceNormals; // per triangle: normalize((p1 - p0) x (p2 - p0)), world space

    size_t vertexCount() const { return positions.size(); }
    size_t triangleCount() const { return triangles.size(); }
};

// How vertex normals are obtained (scene key "normals").
enum class NormalMode { File, Smooth, Flat };

// Recomputes faceNormals from positions and triangles. Degenerate triangles get (0, 0, 0).
void computeFaceNormals(Mesh& mesh);
// Replaces normals by the normalized sum of the unit face normals of the triangles sharing each
// vertex *position* (vertices with equal positions get the same normal; the course's formula).
void computeSmoothNormals(Mesh& mesh);
// Splits vertices so that every triangle has its own three vertices carrying its face normal.
void makeFlat(Mesh& mesh);
// Applies worldFromObject to positions and its inverse transpose to normals (renormalized), then
// recomputes face normals. A transform with negative determinant flips the winding so that
// triangles stay counter-clockwise from their (transformed) outside.
void transformMesh(Mesh& mesh, const glm::mat4& worldFromObject);

struct Bounds {
    glm::vec3 lo{std::numeric_limits<float>::infinity()};
    glm::vec3 hi{-std::numeric_limits<float>::infinity()};
    void extend(const glm::vec3& p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
    void extend(const Bounds& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }
    bool empty() const { return lo.x > hi.x; }
};
Bounds meshBounds(const Mesh& mesh);

} // namespace core
