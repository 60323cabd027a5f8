#include "core/shapes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace core {

namespace {

constexpr double kPi = std::numbers::pi;

// The azimuth convention shared by sphere, torus and cylinder: phi = 2 pi s, direction
// (cos phi, 0, -sin phi), so that sphereUv's s = atan2(-z, x) / (2 pi) equals the column's s.
glm::dvec3 azimuth(double phi) { return {std::cos(phi), 0.0, -std::sin(phi)}; }

// Appends an (nu x nv)-cell grid spanning origin + s u + t v, s, t in [0, 1], with the given unit
// normal; cross(u, v) must point along the normal so that the triangles wind counter-clockwise
// seen from the normal's side. Texture coordinates (s, t).
void addGrid(Mesh& m, glm::dvec3 origin, glm::dvec3 u, glm::dvec3 v, int nu, int nv, glm::vec3 normal) {
    uint32_t base = uint32_t(m.positions.size());
    for (int j = 0; j <= nv; ++j) {
        for (int i = 0; i <= nu; ++i) {
            double s = double(i) / nu, t = double(j) / nv;
            m.positions.push_back(glm::vec3(origin + s * u + t * v));
            m.normals.push_back(normal);
            m.uvs.push_back(glm::vec2(float(s), float(t)));
        }
    }
    auto at = [&](int i, int j) { return base + uint32_t(j * (nu + 1) + i); };
    for (int j = 0; j < nv; ++j) {
        for (int i = 0; i < nu; ++i) {
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    }
}

// The triangles of the torus's and cylinder's side: vertices 0 .. (rings + 1)(segments + 1) - 1
// laid out ring by ring (i), segments + 1 to a ring (j, the seam duplicated); two triangles a cell.
void addRingTriangles(Mesh& m, int segments, int rings) {
    auto at = [&](int i, int j) { return uint32_t(i * (segments + 1) + j); };
    for (int i = 0; i < rings; ++i) {
        for (int j = 0; j < segments; ++j) {
            m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
        }
    }
}

void finish(Mesh& m, uint32_t material = 0) {
    m.materials.assign(m.triangles.size(), material);
    computeFaceNormals(m);
}

} // namespace

glm::vec2 sphereUv(const glm::vec3& d) {
    double s = std::atan2(-double(d.z), double(d.x)) / (2 * kPi);
    if (s < 0) s += 1;
    float sf = float(s);
    if (sf >= 1.0f) sf = 0.0f; // s just below 0 rounds to 1 after the wrap: [0, 1) as documented
    double y = std::clamp(double(d.y), -1.0, 1.0);
    return {sf, float(1.0 - std::acos(y) / kPi)};
}

namespace {

// angle / (2 pi) wrapped to [0, 1), as sphereUv wraps s (a value just below 0 that rounds to 1 in
// float becomes 0).
float turns(double y, double x) {
    double a = std::atan2(y, x) / (2 * kPi);
    if (a < 0) a += 1;
    float f = float(a);
    return f >= 1.0f ? 0.0f : f;
}

} // namespace

glm::vec2 torusUv(const glm::dvec3& p, double majorRadius) {
    double rho = std::sqrt(p.x * p.x + p.z * p.z);
    return {turns(-p.z, p.x), turns(p.y, rho - majorRadius)};
}

glm::vec2 cylinderSideUv(const glm::dvec3& p, double halfHeight) {
    double t = std::clamp((p.y + halfHeight) / (2 * halfHeight), 0.0, 1.0);
    return {turns(-p.z, p.x), float(t)};
}

glm::vec2 cylinderCapUv(const glm::dvec3& p, double radius, int side) {
    return {float(0.5 + 0.5 * p.x / radius), float(0.5 - 0.5 * side * p.z / radius)};
}

size_t sphereTriangles(int segments, int rings) { return 2 * size_t(segments) * size_t(rings - 1); }
size_t planeTriangles(glm::ivec2 sub) { return 2 * size_t(sub.x) * size_t(sub.y); }
size_t cubeTriangles(int n) { return 12 * size_t(n) * size_t(n); }
size_t torusTriangles(int segments, int rings) { return 2 * size_t(segments) * size_t(rings); }
size_t cylinderTriangles(int segments, int rings, bool caps) {
    return 2 * size_t(segments) * size_t(rings) + (caps ? 2 * size_t(segments) : 0);
}

Mesh makeSphere(glm::vec3 center, float radius, int segments, int rings) {
    SD_CHECK(segments >= 3 && rings >= 2 && radius > 0);
    Mesh m;
    glm::dvec3 c(center);
    double r = radius;
    // Pole vertices: one per segment, each with the s of its segment's middle, so that the fan's
    // uvs do not collapse to one point (the analytic uv is undefined at the poles anyway).
    auto addPole = [&](double y, float t) {
        uint32_t base = uint32_t(m.positions.size());
        for (int j = 0; j < segments; ++j) {
            m.positions.push_back(glm::vec3(c + glm::dvec3(0, y * r, 0)));
            m.normals.push_back(glm::vec3(0, float(y), 0));
            m.uvs.push_back({float((j + 0.5) / segments), t});
        }
        return base;
    };
    uint32_t north = addPole(1, 1.0f);
    // Rings 1 .. rings-1, each with segments + 1 columns: the seam column s = 1 duplicates s = 0.
    uint32_t ringBase = uint32_t(m.positions.size());
    for (int i = 1; i < rings; ++i) {
        double theta = kPi * i / rings; // from +Y
        for (int j = 0; j <= segments; ++j) {
            double phi = 2 * kPi * j / segments;
            glm::dvec3 d = azimuth(phi) * std::sin(theta) + glm::dvec3(0, std::cos(theta), 0);
            glm::vec3 n(d);
            m.positions.push_back(glm::vec3(c + r * d));
            m.normals.push_back(glm::normalize(n));
            glm::vec2 uv = sphereUv(glm::normalize(n));
            if (j == 0) uv.x = 0.0f;
            if (j == segments) uv.x = 1.0f;
            m.uvs.push_back(uv);
        }
    }
    uint32_t south = addPole(-1, 0.0f);
    auto at = [&](int i, int j) { return ringBase + uint32_t((i - 1) * (segments + 1) + j); };
    for (int j = 0; j < segments; ++j) m.triangles.push_back({north + uint32_t(j), at(1, j), at(1, j + 1)});
    for (int i = 1; i < rings - 1; ++i) {
        for (int j = 0; j < segments; ++j) {
            // (i, j) above (i + 1, j); j grows counter-clockwise seen from +Y
            m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    }
    for (int j = 0; j < segments; ++j)
        m.triangles.push_back({at(rings - 1, j), south + uint32_t(j), at(rings - 1, j + 1)});
    finish(m);
    SD_CHECK(m.triangles.size() == sphereTriangles(segments, rings));
    return m;
}

Mesh makePlane(glm::vec2 size, glm::ivec2 sub) {
    SD_CHECK(sub.x >= 1 && sub.y >= 1);
    Mesh m;
    double sx = size.x, sz = size.y;
    // s grows with x, t grows towards -z: seen from above with -z up, the texture is upright.
    addGrid(m, {-sx / 2, 0, sz / 2}, {sx, 0, 0}, {0, 0, -sz}, sub.x, sub.y, {0, 1, 0});
    finish(m);
    return m;
}

Mesh makeCube(float size, int n) {
    SD_CHECK(n >= 1);
    Mesh m;
    double h = size / 2.0, e = size;
    // Per face: origin (the corner with uv (0, 0)), u, v with cross(u, v) = outward normal; v is
    // "up" (+y) on the side faces, so textures stand upright seen from outside.
    addGrid(m, {-h, -h, h}, {e, 0, 0}, {0, e, 0}, n, n, {0, 0, 1});    // +z
    addGrid(m, {h, -h, -h}, {-e, 0, 0}, {0, e, 0}, n, n, {0, 0, -1});  // -z
    addGrid(m, {h, -h, h}, {0, 0, -e}, {0, e, 0}, n, n, {1, 0, 0});    // +x
    addGrid(m, {-h, -h, -h}, {0, 0, e}, {0, e, 0}, n, n, {-1, 0, 0});  // -x
    addGrid(m, {-h, h, h}, {e, 0, 0}, {0, 0, -e}, n, n, {0, 1, 0});    // +y
    addGrid(m, {-h, -h, -h}, {e, 0, 0}, {0, 0, e}, n, n, {0, -1, 0});  // -y
    finish(m);
    return m;
}

Mesh makeTorus(float majorRadius, float minorRadius, int segments, int rings) {
    SD_CHECK(segments >= 3 && rings >= 3);
    Mesh m;
    double R = majorRadius, r = minorRadius;
    // (segments + 1) x (rings + 1) vertices: both seams duplicated so uvs do not wrap.
    for (int i = 0; i <= rings; ++i) {
        double theta = 2 * kPi * i / rings; // around the tube, 0 on the outer equator, then up
        for (int j = 0; j <= segments; ++j) {
            double phi = 2 * kPi * j / segments;
            glm::dvec3 a = azimuth(phi);
            glm::dvec3 n = a * std::cos(theta) + glm::dvec3(0, std::sin(theta), 0);
            m.positions.push_back(glm::vec3(a * R + n * r));
            m.normals.push_back(glm::normalize(glm::vec3(n)));
            m.uvs.push_back({float(double(j) / segments), float(double(i) / rings)});
        }
    }
    addRingTriangles(m, segments, rings);
    finish(m);
    return m;
}

Mesh makeCylinder(float radius, float height, int segments, int rings, bool caps) {
    SD_CHECK(segments >= 3 && rings >= 1);
    Mesh m;
    double r = radius, h = height / 2.0;
    // Side: (segments + 1) x (rings + 1) vertices, t = 0 at the bottom, seam duplicated.
    for (int i = 0; i <= rings; ++i) {
        double y = -h + 2 * h * i / rings;
        for (int j = 0; j <= segments; ++j) {
            glm::dvec3 a = azimuth(2 * kPi * j / segments);
            m.positions.push_back(glm::vec3(a * r + glm::dvec3(0, y, 0)));
            m.normals.push_back(glm::normalize(glm::vec3(a)));
            m.uvs.push_back({float(double(j) / segments), float(double(i) / rings)});
        }
    }
    addRingTriangles(m, segments, rings);
    if (caps) {
        // Fans around a centre vertex; planar uvs, upright seen from outside (-z up from above,
        // +z up from below).
        for (int side = 1; side >= -1; side -= 2) {
            double y = side * h;
            uint32_t centre = uint32_t(m.positions.size());
            glm::vec3 n(0, float(side), 0);
            m.positions.push_back(glm::vec3(0, float(y), 0));
            m.normals.push_back(n);
            m.uvs.push_back({0.5f, 0.5f});
            for (int j = 0; j < segments; ++j) {
                glm::dvec3 a = azimuth(2 * kPi * j / segments);
                m.positions.push_back(glm::vec3(a * r + glm::dvec3(0, y, 0)));
                m.normals.push_back(n);
                m.uvs.push_back({float(0.5 + 0.5 * a.x), float(0.5 - 0.5 * side * a.z)});
            }
            for (int j = 0; j < segments; ++j) {
                uint32_t p = centre + 1 + uint32_t(j), q = centre + 1 + uint32_t((j + 1) % segments);
                if (side > 0)
                    m.triangles.push_back({centre, p, q}); // counter-clockwise from +y
                else
                    m.triangles.push_back({centre, q, p});
            }
        }
    }
    finish(m);
    SD_CHECK(m.triangles.size() == cylinderTriangles(segments, rings, caps));
    return m;
}

Mesh makeQuad(const glm::vec3 corners[4], const glm::vec2 uvs[4]) {
    Mesh m;
    // The course's corner order: 0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right; the
    // triangles (0 2 1) and (1 2 3) are both counter-clockwise seen from the front.
    glm::vec3 n = glm::cross(corners[2] - corners[0], corners[1] - corners[0]) +
                  glm::cross(corners[2] - corners[1], corners[3] - corners[1]);
    float len = glm::length(n);
    n = len > 0 ? n / len : glm::vec3(0, 0, 1);
    for (int k = 0; k < 4; ++k) {
        m.positions.push_back(corners[k]);
        m.normals.push_back(n);
        m.uvs.push_back(uvs[k]);
    }
    m.triangles = {{0, 2, 1}, {1, 2, 3}};
    finish(m);
    return m;
}

const char* toString(Shape shape) {
    switch (shape) {
    case Shape::Sphere: return "sphere";
    case Shape::Plane: return "plane";
    case Shape::Cube: return "cube";
    case Shape::Torus: return "torus";
    case Shape::Cylinder: return "cylinder";
    case Shape::Quad: return "quad";
    case Shape::Mesh: return "mesh";
    }
    return "?";
}

Mesh makeShape(Shape shape, const ShapeParams& p) {
    switch (shape) {
    case Shape::Sphere: return makeSphere(p.center, p.radius, p.segments, p.rings);
    case Shape::Plane: return makePlane(p.planeSize, p.planeSubdivisions);
    case Shape::Cube: return makeCube(p.size, p.subdivisions);
    case Shape::Torus: return makeTorus(p.majorRadius, p.minorRadius, p.segments, p.rings);
    case Shape::Cylinder: return makeCylinder(p.radius, p.height, p.segments, p.rings, p.caps);
    case Shape::Quad: return makeQuad(p.corners, p.uvs);
    case Shape::Mesh: break;
    }
    SD_CHECK(false);
}

size_t shapeTriangles(Shape shape, const ShapeParams& p) {
    switch (shape) {
    case Shape::Sphere: return sphereTriangles(p.segments, p.rings);
    case Shape::Plane: return planeTriangles(p.planeSubdivisions);
    case Shape::Cube: return cubeTriangles(p.subdivisions);
    case Shape::Torus: return torusTriangles(p.segments, p.rings);
    case Shape::Cylinder: return cylinderTriangles(p.segments, p.rings, p.caps);
    case Shape::Quad: return 2;
    case Shape::Mesh: return 0;
    }
    return 0;
}

} // namespace core
