#include "core/mesh.h"

#include <cmath>
#include <cstring>
#include <unordered_map>
#include <utility>

#include "core/error.h"

namespace core {

glm::vec3 faceNormal(const Mesh& mesh, const glm::uvec3& t) {
    const glm::vec3& p0 = mesh.positions[t.x];
    const glm::vec3& p1 = mesh.positions[t.y];
    const glm::vec3& p2 = mesh.positions[t.z];
    // In double: at scene scale 1e11 the cross product is ~1e20 and its squared length overflows
    // float, which made every face of a big sphere "degenerate" (no normal, shadow acne).
    const glm::dvec3 ng = glm::cross(glm::dvec3(p1) - glm::dvec3(p0), glm::dvec3(p2) - glm::dvec3(p0));
    const double len = glm::length(ng);
    // A zero or non-finite length means a degenerate triangle: it covers no pixel, so any normal
    // would do; (0, 0, 0) keeps it out of the smooth sums.
    if (!(len > 0) || !std::isfinite(len)) return glm::vec3(0);
    return glm::vec3(ng / len);
}

namespace {

// Hash of a position by its bits, with -0 folded onto +0 so that equal positions share a key.
struct PositionKey {
    float x, y, z;
    bool operator==(const PositionKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PositionHash {
    size_t operator()(const PositionKey& k) const {
        uint32_t b[3];
        float v[3] = {k.x + 0.0f, k.y + 0.0f, k.z + 0.0f}; // -0 + 0 = +0
        std::memcpy(b, v, sizeof b);
        size_t h = b[0];
        h = h * 0x9E3779B97F4A7C15ull ^ b[1];
        h = h * 0x9E3779B97F4A7C15ull ^ b[2];
        return h ^ (h >> 29);
    }
};

} // namespace

void computeFaceNormals(Mesh& mesh) {
    mesh.faceNormals.resize(mesh.triangles.size());
    for (size_t i = 0; i < mesh.triangles.size(); ++i) mesh.faceNormals[i] = faceNormal(mesh, mesh.triangles[i]);
}

void computeSmoothNormals(Mesh& mesh) {
    computeFaceNormals(mesh);
    // One accumulator per distinct position: vertices split for uvs (a seam) still get one normal.
    std::unordered_map<PositionKey, uint32_t, PositionHash> slotOf;
    slotOf.reserve(mesh.positions.size());
    std::vector<uint32_t> slot(mesh.positions.size());
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        const glm::vec3& p = mesh.positions[v];
        auto [it, inserted] = slotOf.try_emplace(PositionKey{p.x, p.y, p.z}, uint32_t(slotOf.size()));
        slot[v] = it->second;
    }
    std::vector<glm::vec3> sum(slotOf.size(), glm::vec3(0));
    std::vector<glm::vec3> anyFace(slotOf.size(), glm::vec3(0));
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::vec3& n = mesh.faceNormals[t];
        const glm::uvec3& tri = mesh.triangles[t];
        for (int k = 0; k < 3; ++k) {
            uint32_t s = slot[tri[k]];
            sum[s] += n; // unit face normals, not area-weighted (the course's formula)
            if (anyFace[s] == glm::vec3(0)) anyFace[s] = n;
        }
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        glm::vec3 s = sum[slot[v]];
        float len = glm::length(s);
        if (len > 1e-6f) {
            mesh.normals[v] = s / len;
        } else if (anyFace[slot[v]] != glm::vec3(0)) {
            // Opposite faces cancel (a two-sided sheet): keep one face's normal rather than none.
            mesh.normals[v] = anyFace[slot[v]];
        } else {
            mesh.normals[v] = glm::vec3(0, 0, 1); // only degenerate triangles touch it: never seen
        }
    }
}

void makeFlat(Mesh& mesh) {
    computeFaceNormals(mesh);
    Mesh flat;
    size_t n = mesh.triangles.size();
    flat.positions.resize(3 * n);
    flat.normals.resize(3 * n);
    flat.uvs.resize(3 * n);
    flat.triangles.resize(n);
    const bool hasUv = mesh.uvs.size() == mesh.positions.size();
    for (size_t t = 0; t < n; ++t) {
        glm::vec3 fn = mesh.faceNormals[t];
        if (fn == glm::vec3(0)) fn = glm::vec3(0, 0, 1); // degenerate: covers no pixel
        for (int k = 0; k < 3; ++k) {
            uint32_t src = mesh.triangles[t][k];
            size_t dst = 3 * t + size_t(k);
            flat.positions[dst] = mesh.positions[src];
            flat.normals[dst] = fn;
            flat.uvs[dst] = hasUv ? mesh.uvs[src] : glm::vec2(0);
        }
        flat.triangles[t] = glm::uvec3(uint32_t(3 * t), uint32_t(3 * t + 1), uint32_t(3 * t + 2));
    }
    flat.materials = std::move(mesh.materials);
    flat.faceNormals = std::move(mesh.faceNormals);
    mesh = std::move(flat);
}

void transformMesh(Mesh& mesh, const glm::mat4& worldFromObject) {
    // Double precision for the matrix inverse: a badly scaled transform must not lose the normals.
    glm::dmat4 m(worldFromObject);
    glm::dmat3 normalFromObject = glm::transpose(glm::inverse(glm::dmat3(m)));
    for (glm::vec3& p : mesh.positions) p = glm::vec3(m * glm::dvec4(glm::dvec3(p), 1.0));
    for (glm::vec3& n : mesh.normals) {
        glm::dvec3 t = normalFromObject * glm::dvec3(n);
        double len = glm::length(t);
        n = len > 0 ? glm::vec3(t / len) : glm::vec3(0, 0, 1);
    }
    // A mirror (negative determinant) turns counter-clockwise into clockwise: swap two corners
    // so that Ng still points to the side the (transformed) normals point to.
    if (glm::determinant(glm::dmat3(m)) < 0)
        for (glm::uvec3& t : mesh.triangles) std::swap(t.y, t.z);
    computeFaceNormals(mesh);
}

Bounds meshBounds(const Mesh& mesh) {
    Bounds b;
    for (const glm::vec3& p : mesh.positions) b.extend(p);
    return b;
}

} // namespace core
