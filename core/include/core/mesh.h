#pragma once
// World-space triangle meshes: the plain data both renderers consume as they are.
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace core {

// A mesh's vertex positions with one zero vec3 kept past the last, always: Embree reads vertices
// with 16-byte loads, so 4 bytes after the last one must be readable, and a renderer can then
// share these arrays as they are (no copy). A copy of the mesh copies the padding with it, which
// spare vector capacity (the earlier rule) did not. The vector interface the code uses.
class Positions {
  public:
    Positions() : v_(1, glm::vec3(0)) {}
    Positions(std::initializer_list<glm::vec3> values) : v_(values) { v_.emplace_back(0); }
    Positions(size_t n, const glm::vec3& value) : v_(n, value) { v_.emplace_back(0); }
    Positions& operator=(std::initializer_list<glm::vec3> values) {
        v_ = values;
        v_.emplace_back(0);
        return *this;
    }

    size_t size() const { return v_.size() - 1; }
    bool empty() const { return size() == 0; }
    void reserve(size_t n) { v_.reserve(n + 1); }
    void resize(size_t n, const glm::vec3& value = glm::vec3(0)) {
        v_.pop_back();
        v_.resize(n, value);
        v_.emplace_back(0);
    }
    void clear() { v_.assign(1, glm::vec3(0)); }
    void push_back(const glm::vec3& p) {
        v_.back() = p;
        v_.emplace_back(0);
    }
    glm::vec3& operator[](size_t i) { return v_[i]; }
    const glm::vec3& operator[](size_t i) const { return v_[i]; }
    glm::vec3* data() { return v_.data(); }
    const glm::vec3* data() const { return v_.data(); } // size() + 1 readable, the last zero
    glm::vec3* begin() { return v_.data(); }
    glm::vec3* end() { return v_.data() + size(); }
    const glm::vec3* begin() const { return v_.data(); }
    const glm::vec3* end() const { return v_.data() + size(); }
    std::vector<glm::vec3> toVector() const { return {begin(), end()}; }
    bool operator==(const Positions& o) const { return v_ == o.v_; }
    bool operator==(const std::vector<glm::vec3>& o) const { return std::equal(begin(), end(), o.begin(), o.end()); }

  private:
    std::vector<glm::vec3> v_; // size() + 1 elements
};

// Indexed triangles with per-vertex attributes (all arrays of one vertex count) and per-triangle
// data. Triangles are counter-clockwise seen from their front side: Ng = (p1 - p0) x (p2 - p0).
struct Mesh {
    Positions positions;               // world space, padded for Embree (above)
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

// The unit normal of triangle t of `mesh`, normalize((p1 - p0) x (p2 - p0)) computed in double (a
// float cross product's squared length overflows near scene scale 1e11); (0, 0, 0) for a
// degenerate triangle.
glm::vec3 faceNormal(const Mesh& mesh, const glm::uvec3& t);
// Recomputes faceNormals from positions and triangles (faceNormal of each). Degenerate triangles
// get (0, 0, 0).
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
