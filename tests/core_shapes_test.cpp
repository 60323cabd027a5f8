// Procedural shapes: triangle counts against the documented formulas, unit outward normals,
// counter-clockwise winding seen from outside, uvs in [0, 1], closed surfaces, and the volumes
// that follow from the divergence theorem.
#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "core/mesh.h"
#include "core/shapes.h"

namespace {

constexpr double kPi = std::numbers::pi;

// Signed volume enclosed by a closed triangle mesh: sum of p0 . (p1 x p2) / 6. Positive exactly
// when the triangles wind counter-clockwise seen from outside.
double signedVolume(const core::Mesh& m) {
    double v = 0;
    for (const auto& t : m.triangles) {
        glm::dvec3 a(m.positions[t.x]), b(m.positions[t.y]), c(m.positions[t.z]);
        v += glm::dot(a, glm::cross(b, c)) / 6.0;
    }
    return v;
}

// Every edge (by quantized position) is used exactly once in each direction: a closed,
// consistently oriented surface.
void expectClosedAndOriented(const core::Mesh& m) {
    auto key = [&](uint32_t i) {
        glm::vec3 p = m.positions[i];
        return std::make_tuple(std::lround(p.x * 1e5), std::lround(p.y * 1e5), std::lround(p.z * 1e5));
    };
    std::map<std::pair<std::tuple<long, long, long>, std::tuple<long, long, long>>, int> directed;
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) directed[{key(t[k]), key(t[(k + 1) % 3])}]++;
    size_t bad = 0;
    for (const auto& [edge, count] : directed) {
        if (edge.first == edge.second) continue; // collapsed edge at a pole
        auto rev = directed.find({edge.second, edge.first});
        if (count != 1 || rev == directed.end() || rev->second != 1) ++bad;
    }
    EXPECT_EQ(bad, 0u) << "edges not shared by exactly two opposite half-edges";
}

// Shared checks: array sizes, unit normals, uvs in [0, 1], face normals consistent with winding.
void expectWellFormed(const core::Mesh& m) {
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_EQ(m.uvs.size(), m.positions.size());
    ASSERT_EQ(m.materials.size(), m.triangles.size());
    ASSERT_EQ(m.faceNormals.size(), m.triangles.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_NEAR(glm::length(m.normals[i]), 1.0f, 1e-5f) << "vertex " << i;
        EXPECT_GE(m.uvs[i].x, 0.0f);
        EXPECT_LE(m.uvs[i].x, 1.0f);
        EXPECT_GE(m.uvs[i].y, 0.0f);
        EXPECT_LE(m.uvs[i].y, 1.0f);
    }
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        for (int k = 0; k < 3; ++k) ASSERT_LT(m.triangles[t][k], m.positions.size());
        // The triangle's winding agrees with its vertex normals: Ng on the normals' side.
        glm::vec3 avg = m.normals[m.triangles[t].x] + m.normals[m.triangles[t].y] + m.normals[m.triangles[t].z];
        EXPECT_GT(glm::dot(m.faceNormals[t], avg), 0.0f) << "triangle " << t;
    }
}

// For a convex shape around `centre`: every vertex normal and every face normal point away from it.
void expectOutwardFromCentre(const core::Mesh& m, glm::vec3 centre) {
    for (size_t i = 0; i < m.positions.size(); ++i)
        EXPECT_GT(glm::dot(m.normals[i], m.positions[i] - centre), 0.0f) << "vertex " << i;
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        glm::vec3 c = (m.positions[m.triangles[t].x] + m.positions[m.triangles[t].y] + m.positions[m.triangles[t].z]) / 3.0f;
        if (m.faceNormals[t] == glm::vec3(0)) continue;
        EXPECT_GT(glm::dot(m.faceNormals[t], c - centre), 0.0f) << "triangle " << t;
    }
}

TEST(Shapes, SphereCountsNormalsUvsVolume) {
    for (auto [seg, rings] : {std::pair{3, 2}, {8, 5}, {17, 9}, {64, 32}}) {
        SCOPED_TRACE(testing::Message() << "segments " << seg << " rings " << rings);
        glm::vec3 c(1, -2, 0.5f);
        core::Mesh m = core::makeSphere(c, 2.0f, seg, rings);
        EXPECT_EQ(m.triangleCount(), size_t(2 * seg * (rings - 1)));
        EXPECT_EQ(core::sphereTriangles(seg, rings), size_t(2 * seg * (rings - 1)));
        EXPECT_EQ(m.vertexCount(), size_t(2 * seg + (rings - 1) * (seg + 1)));
        expectWellFormed(m);
        expectOutwardFromCentre(m, c);
        expectClosedAndOriented(m);
        for (size_t i = 0; i < m.positions.size(); ++i) {
            EXPECT_NEAR(glm::length(m.positions[i] - c), 2.0f, 1e-5f);
            // The normal is the analytic one: the direction from the centre.
            glm::vec3 d = glm::normalize(m.positions[i] - c);
            EXPECT_NEAR(glm::length(m.normals[i] - d), 0.0f, 1e-5f);
        }
        // Inscribed polyhedron: volume positive and below the sphere's 4/3 pi r^3.
        double v = signedVolume(m); // translation-invariant for a closed surface
        EXPECT_GT(v, 0.0);
        EXPECT_LT(v, 4.0 / 3.0 * kPi * 8.0);
    }
    // A fine sphere approaches the closed-form volume.
    core::Mesh fine = core::makeSphere({0, 0, 0}, 1.0f, 256, 128);
    EXPECT_NEAR(signedVolume(fine), 4.0 / 3.0 * kPi, 4.0 / 3.0 * kPi * 1e-3);
}

TEST(Shapes, SphereVertexUvsMatchTheAnalyticFormula) {
    core::Mesh m = core::makeSphere({0, 0, 0}, 1.0f, 16, 8);
    size_t seam = 0;
    for (size_t i = 0; i < m.positions.size(); ++i) {
        glm::vec3 d = m.normals[i];
        if (std::fabs(d.y) > 0.99999f) {
            EXPECT_FLOAT_EQ(m.uvs[i].y, d.y > 0 ? 1.0f : 0.0f); // poles: t = 1 at +Y
            continue;
        }
        glm::vec2 a = core::sphereUv(d);
        if (m.uvs[i].x == 1.0f) { // the duplicated seam column
            ++seam;
            EXPECT_NEAR(a.x, 0.0f, 1e-6f);
        } else {
            EXPECT_NEAR(m.uvs[i].x, a.x, 1e-6f);
        }
        EXPECT_NEAR(m.uvs[i].y, a.y, 1e-6f);
    }
    EXPECT_EQ(seam, 7u); // one per inner ring
    // sphereUv's closed form at a few directions.
    EXPECT_NEAR(core::sphereUv({1, 0, 0}).x, 0.0f, 1e-7f);
    EXPECT_NEAR(core::sphereUv({0, 0, -1}).x, 0.25f, 1e-7f);
    EXPECT_NEAR(core::sphereUv({-1, 0, 0}).x, 0.5f, 1e-7f);
    EXPECT_NEAR(core::sphereUv({0, 0, 1}).x, 0.75f, 1e-7f);
    EXPECT_NEAR(core::sphereUv({0, 1, 0}).y, 1.0f, 1e-7f);
    EXPECT_NEAR(core::sphereUv({1, 0, 0}).y, 0.5f, 1e-7f);
    EXPECT_LT(core::sphereUv(glm::normalize(glm::vec3(1, 0, 1e-9f))).x, 1.0f); // wraps into [0, 1)
}

TEST(Shapes, PlaneCountsAndOrientation) {
    for (auto sub : {glm::ivec2(1, 1), glm::ivec2(3, 2), glm::ivec2(10, 10)}) {
        core::Mesh m = core::makePlane({4, 2}, sub);
        EXPECT_EQ(m.triangleCount(), size_t(2 * sub.x * sub.y));
        EXPECT_EQ(core::planeTriangles(sub), size_t(2 * sub.x * sub.y));
        EXPECT_EQ(m.vertexCount(), size_t((sub.x + 1) * (sub.y + 1)));
        expectWellFormed(m);
        for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_NEAR(m.faceNormals[t].y, 1.0f, 1e-6f);
        double area = 0;
        for (const auto& t : m.triangles)
            area += 0.5 * glm::length(glm::cross(glm::dvec3(m.positions[t.y] - m.positions[t.x]),
                                                 glm::dvec3(m.positions[t.z] - m.positions[t.x])));
        EXPECT_NEAR(area, 8.0, 1e-5);
        core::Bounds b = core::meshBounds(m);
        EXPECT_EQ(b.lo, glm::vec3(-2, 0, -1));
        EXPECT_EQ(b.hi, glm::vec3(2, 0, 1));
    }
    // uv (0, 0) at (-x, +z), (1, 1) at (+x, -z): upright seen from above with -z up.
    core::Mesh m = core::makePlane({2, 2}, {1, 1});
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_FLOAT_EQ(m.uvs[i].x, (m.positions[i].x + 1) / 2);
        EXPECT_FLOAT_EQ(m.uvs[i].y, (1 - m.positions[i].z) / 2);
    }
}

TEST(Shapes, CubeCountsFlatFacesVolume) {
    for (int n : {1, 2, 5}) {
        core::Mesh m = core::makeCube(2.0f, n);
        EXPECT_EQ(m.triangleCount(), size_t(12 * n * n));
        EXPECT_EQ(core::cubeTriangles(n), size_t(12 * n * n));
        EXPECT_EQ(m.vertexCount(), size_t(6 * (n + 1) * (n + 1))); // 24 for n = 1
        expectWellFormed(m);
        expectOutwardFromCentre(m, {0, 0, 0});
        expectClosedAndOriented(m);
        EXPECT_NEAR(signedVolume(m), 8.0, 1e-5);
        // Flat faces: each vertex normal is an axis, equal to the face normals it touches.
        for (size_t t = 0; t < m.triangleCount(); ++t)
            for (int k = 0; k < 3; ++k) EXPECT_EQ(m.normals[m.triangles[t][k]], m.faceNormals[t]);
    }
}

TEST(Shapes, TorusCountsNormalsVolume) {
    for (auto [seg, rings] : {std::pair{3, 3}, {12, 8}, {64, 32}}) {
        SCOPED_TRACE(testing::Message() << "segments " << seg << " rings " << rings);
        const float R = 1.5f, r = 0.5f;
        core::Mesh m = core::makeTorus(R, r, seg, rings);
        EXPECT_EQ(m.triangleCount(), size_t(2 * seg * rings));
        EXPECT_EQ(core::torusTriangles(seg, rings), size_t(2 * seg * rings));
        expectWellFormed(m);
        expectClosedAndOriented(m);
        // Outward from the tube's centre circle: n . (p - c) = r with c = R * (p.x, 0, p.z) / |.|.
        for (size_t i = 0; i < m.positions.size(); ++i) {
            glm::vec3 p = m.positions[i];
            glm::vec3 c = R * glm::normalize(glm::vec3(p.x, 0, p.z));
            EXPECT_NEAR(glm::dot(m.normals[i], p - c), r, 1e-5f);
        }
        EXPECT_GT(signedVolume(m), 0.0);
    }
    core::Mesh fine = core::makeTorus(1.5f, 0.5f, 256, 128);
    EXPECT_NEAR(signedVolume(fine), 2 * kPi * kPi * 1.5 * 0.25, 2 * kPi * kPi * 1.5 * 0.25 * 1e-3);
}

TEST(Shapes, CylinderCountsCapsVolume) {
    for (auto [seg, rings] : {std::pair{3, 1}, {16, 1}, {16, 4}}) {
        SCOPED_TRACE(testing::Message() << "segments " << seg << " rings " << rings);
        core::Mesh capped = core::makeCylinder(1.0f, 3.0f, seg, rings, true);
        EXPECT_EQ(capped.triangleCount(), size_t(2 * seg * rings + 2 * seg));
        EXPECT_EQ(core::cylinderTriangles(seg, rings, true), size_t(2 * seg * (rings + 1)));
        expectWellFormed(capped);
        expectOutwardFromCentre(capped, {0, 0, 0});
        expectClosedAndOriented(capped);
        // A prism over a regular seg-gon: volume = seg/2 sin(2 pi/seg) r^2 h exactly.
        EXPECT_NEAR(signedVolume(capped), seg / 2.0 * std::sin(2 * kPi / seg) * 3.0, 1e-4);

        core::Mesh open = core::makeCylinder(1.0f, 3.0f, seg, rings, false);
        EXPECT_EQ(open.triangleCount(), size_t(2 * seg * rings));
        EXPECT_EQ(core::cylinderTriangles(seg, rings, false), size_t(2 * seg * rings));
        expectWellFormed(open);
        expectOutwardFromCentre(open, {0, 0, 0});
    }
}

TEST(Shapes, QuadIsTheCoursesQuadWithConsistentWinding) {
    const glm::vec3 corners[4] = {{-0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}};
    const glm::vec2 uvs[4] = {{0, 1}, {1, 1}, {0, 0}, {1, 0}};
    core::Mesh m = core::makeQuad(corners, uvs);
    ASSERT_EQ(m.triangleCount(), 2u);
    EXPECT_EQ(m.triangles[0], glm::uvec3(0, 2, 1));
    EXPECT_EQ(m.triangles[1], glm::uvec3(1, 2, 3));
    expectWellFormed(m);
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(m.normals[size_t(k)], glm::vec3(0, 0, 1)); // the front normal on all four
        EXPECT_EQ(m.uvs[size_t(k)], uvs[k]);
    }
    EXPECT_EQ(m.faceNormals[0], glm::vec3(0, 0, 1));
    EXPECT_EQ(m.faceNormals[1], glm::vec3(0, 0, 1));
}

} // namespace

TEST(Shapes, MeshPositionsKeepEmbreesPaddingThroughCopies) {
    // core::Positions keeps one zero vertex readable past the last (Embree's 16-byte loads), so a
    // renderer can share the array; a copied or moved mesh keeps it, whatever its capacity.
    core::Mesh m = core::makeSphere(glm::vec3(0), 1, 8, 4);
    core::Mesh copy = m;
    std::vector<core::Mesh> moved;
    moved.push_back(core::Mesh(m));
    for (const core::Mesh* x : {&m, &copy, &moved[0]}) {
        ASSERT_EQ(x->positions.size(), m.positions.size());
        EXPECT_TRUE(x->positions == m.positions.toVector());
        EXPECT_EQ(x->positions.data()[x->positions.size()], glm::vec3(0));
    }
    copy.positions.push_back(glm::vec3(5));
    EXPECT_EQ(copy.positions[copy.positions.size() - 1], glm::vec3(5));
    EXPECT_EQ(copy.positions.data()[copy.positions.size()], glm::vec3(0));
    copy.positions.resize(2, glm::vec3(7));
    EXPECT_EQ(copy.positions.size(), 2u);
    EXPECT_EQ(copy.positions.data()[2], glm::vec3(0));
}
