// OBJ + MTL loading: triangulation (area preserved), negative indices, computed normals, CRLF,
// usemtl per face with map_Kd, the spec's errors with file and line, and Debian's
// assimp-testmodels: each valid-looking file loads or is refused with core::Error, never a crash;
// every file in invalid/ is refused.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/obj.h"
#include "core/scene.h"

namespace {

namespace fs = std::filesystem;
const fs::path kData = fs::path(SHADEDIFF_TEST_DATA) / "obj";

core::Mesh load(const std::string& name, core::Scene& scene, core::ObjLoadOptions opt = {}) {
    return core::mergeObj(scene, core::loadObj(kData / name, opt), opt.useMtl ? std::nullopt : std::optional<int>(0));
}

double area(const core::Mesh& m) {
    double a = 0;
    for (const auto& t : m.triangles)
        a += 0.5 * glm::length(glm::cross(glm::dvec3(m.positions[t.y] - m.positions[t.x]),
                                          glm::dvec3(m.positions[t.z] - m.positions[t.x])));
    return a;
}

// `file` reads as the same mesh as quad.obj: positions, uvs, normals and triangles.
void expectSameMeshAsQuad(const std::string& file) {
    core::Scene s1, s2;
    core::Mesh a = load("quad.obj", s1), b = load(file, s2);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.uvs, b.uvs);
    EXPECT_EQ(a.normals, b.normals);
    EXPECT_EQ(a.triangles, b.triangles);
}

std::string errorOf(const std::string& name, core::ObjLoadOptions opt = {}) {
    core::Scene scene;
    try {
        load(name, scene, opt);
    } catch (const core::Error& e) {
        EXPECT_EQ(e.exitCode(), core::kExitBadInput);
        return e.what();
    }
    ADD_FAILURE() << name << " loaded but should have been refused";
    return "";
}

TEST(Obj, QuadIsTwoCounterClockwiseTrianglesWithFileNormalsAndUvs) {
    core::Scene scene;
    core::Mesh m = load("quad.obj", scene);
    ASSERT_EQ(m.triangleCount(), 2u);
    EXPECT_EQ(m.vertexCount(), 4u);
    EXPECT_NEAR(area(m), 1.0, 1e-6);
    for (size_t t = 0; t < 2; ++t) EXPECT_EQ(m.faceNormals[t], glm::vec3(0, 0, 1));
    for (size_t v = 0; v < 4; ++v) {
        EXPECT_EQ(m.normals[v], glm::vec3(0, 0, 1));
        EXPECT_EQ(m.uvs[v], glm::vec2(m.positions[v].x, m.positions[v].y)); // vt = (x, y) in this file
    }
    // No mtllib, no usemtl: the scene's default material.
    ASSERT_EQ(scene.materials.size(), 1u);
    EXPECT_EQ(scene.materials[0].name, "(default)");
    EXPECT_EQ(m.materials, std::vector<uint32_t>(2, 0));
}

TEST(Obj, NGonsAreTriangulatedPreservingArea) {
    core::Scene scene;
    core::Mesh m = load("ngon.obj", scene);
    EXPECT_EQ(m.triangleCount(), 8u); // two hexagons, n - 2 = 4 triangles each
    // Convex regular hexagon of radius 1 (3 sqrt(3) / 2) plus the concave L of area 3.
    EXPECT_NEAR(area(m), 3.0 * std::sqrt(3.0) / 2.0 + 3.0, 1e-5);
    for (const glm::vec3& n : m.faceNormals) EXPECT_NEAR(n.z, 1.0f, 1e-6f); // all facing +Z
}

TEST(Obj, NegativeIndicesEqualPositiveOnes) {
    expectSameMeshAsQuad("negative.obj");
}

TEST(Obj, CrlfLineEndingsReadLikeLf) {
    std::ifstream in(kData / "crlf.obj", std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    ASSERT_NE(ss.str().find("\r\n"), std::string::npos) << "the test file lost its CRLF endings";
    expectSameMeshAsQuad("crlf.obj");
}

TEST(Obj, MissingNormalsAreTheNormalizedSumOfUnitFaceNormals) {
    core::Scene scene;
    core::Mesh m = load("no_vn.obj", scene);
    ASSERT_EQ(m.triangleCount(), 4u);
    // The origin corner touches the faces with normals -x, -y, -z: (-1, -1, -1) / sqrt 3.
    // Corner (1, 0, 0) touches -y, -z and (1, 1, 1)/sqrt 3.
    const double s3 = 1.0 / std::sqrt(3.0);
    for (size_t v = 0; v < m.vertexCount(); ++v) {
        glm::dvec3 p(m.positions[v]);
        glm::dvec3 expected;
        if (p == glm::dvec3(0)) expected = glm::dvec3(-1, -1, -1);
        else {
            // The corner on axis k: faces with normals -e_i, -e_j (i, j != k) and (1,1,1)/sqrt 3.
            expected = glm::dvec3(s3);
            for (int i = 0; i < 3; ++i)
                if (p[i] == 0) expected[i] -= 1;
        }
        expected = glm::normalize(expected);
        EXPECT_NEAR(glm::length(glm::dvec3(m.normals[v]) - expected), 0.0, 1e-6) << "vertex " << v;
        EXPECT_EQ(m.uvs[v], glm::vec2(0, 0)); // no vt either
    }
    // Flat: every triangle its own three vertices carrying its face normal.
    core::ObjLoadOptions flat;
    flat.normals = core::NormalMode::Flat;
    core::Mesh f = load("no_vn.obj", scene, flat);
    EXPECT_EQ(f.vertexCount(), 12u);
    for (size_t t = 0; t < 4; ++t)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(f.normals[f.triangles[t][k]], f.faceNormals[t]);
}

TEST(Obj, SmoothModeIgnoresFileNormals) {
    core::Scene scene;
    core::ObjLoadOptions smooth;
    smooth.normals = core::NormalMode::Smooth;
    core::Mesh m = load("no_vt.obj", scene, smooth);
    for (const glm::vec3& n : m.normals) EXPECT_NEAR(glm::length(n - glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
    core::Mesh f = load("no_vt.obj", scene);
    for (const glm::vec2& uv : f.uvs) EXPECT_EQ(uv, glm::vec2(0, 0));
}

TEST(Obj, UsemtlPerFaceWithMtlValuesAndMapKd) {
    core::Scene scene;
    core::Mesh m = load("usemtl.obj", scene);
    ASSERT_EQ(m.triangleCount(), 2u);
    ASSERT_EQ(scene.materials.size(), 2u);
    const core::Material& red = scene.materials[m.materials[0]];
    const core::Material& tex = scene.materials[m.materials[1]];
    EXPECT_EQ(red.name, "usemtl.obj:red");
    EXPECT_EQ(red.ambient, glm::vec3(0.1f, 0, 0));
    EXPECT_EQ(red.diffuse, glm::vec3(0.7f, 0, 0));
    EXPECT_EQ(red.specular, glm::vec3(1));
    EXPECT_EQ(red.emission, glm::vec3(0, 0, 0.5f));
    EXPECT_EQ(red.shininess, 64.0f);
    EXPECT_EQ(red.texture, -1);
    EXPECT_EQ(tex.name, "usemtl.obj:textured");
    EXPECT_EQ(tex.diffuse, glm::vec3(1));
    EXPECT_EQ(tex.ambient, glm::vec3(1));    // absent Ka: = Kd, the scene's default rule
    EXPECT_EQ(tex.specular, glm::vec3(0));   // absent Ks
    EXPECT_EQ(tex.shininess, 32.0f);         // absent Ns
    ASSERT_EQ(tex.texture, 0);
    ASSERT_EQ(scene.textures.size(), 1u);
    const core::Texture& t = scene.textures[0];
    EXPECT_EQ(t.width, 2);
    EXPECT_EQ(t.height, 2);
    // GL row order: row 0 is the image's bottom row (blue, white); sRGB 255 decodes to 1.
    EXPECT_EQ(t.texel(0, 0), glm::vec4(0, 0, 1, 1));
    EXPECT_EQ(t.texel(1, 1), glm::vec4(0, 1, 0, 1));

    // With an override every triangle takes it and no MTL material is added.
    core::Scene s2;
    s2.materials.push_back(core::Material{});
    core::ObjLoadOptions opt;
    opt.useMtl = false;
    core::Mesh o = load("usemtl.obj", s2, opt);
    EXPECT_EQ(o.materials, std::vector<uint32_t>(2, 0));
    EXPECT_EQ(s2.materials.size(), 1u);
    EXPECT_TRUE(s2.textures.empty());
}

TEST(Obj, ErrorsNameTheFileTheLineAndTheProblem) {
    auto expectHas = [](const std::string& msg, std::initializer_list<const char*> parts) {
        for (const char* p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    };
    expectHas(errorOf("index0.obj"), {"index0.obj:4:", "index 0"});
    expectHas(errorOf("out_of_range.obj"), {"out_of_range.obj:4:", "vertex index 4 out of range", "3 defined"});
    expectHas(errorOf("vt_out_of_range.obj"), {"vt_out_of_range.obj:5:", "texture coordinate index 2 out of range"});
    expectHas(errorOf("nan_vertex.obj"), {"nan_vertex.obj:2:", "'nan' is not a finite number"});
    expectHas(errorOf("inf_normal.obj"), {"inf_normal.obj:4:", "not a finite number"});
    expectHas(errorOf("no_faces.obj"), {"no_faces.obj:", "no faces"});
    expectHas(errorOf("short_face.obj"), {"short_face.obj:3:", "at least 3 vertices"});
    expectHas(errorOf("missing_mtl.obj"), {"missing_mtl.obj:2:", "mtllib 'nothere.mtl' not found"});
    expectHas(errorOf("usemtl_missing.obj"), {"usemtl_missing.obj:5:", "usemtl 'blue'", "no such material"});
    expectHas(errorOf("does_not_exist.obj"), {"does_not_exist.obj", "not found"});
    // A missing MTL is no error when the object gives its own material.
    core::Scene scene;
    scene.materials.push_back(core::Material{});
    core::ObjLoadOptions opt;
    opt.useMtl = false;
    EXPECT_EQ(load("missing_mtl.obj", scene, opt).triangleCount(), 1u);
    // The triangle budget is checked from the pre-scan.
    core::ObjLoadOptions tight;
    tight.maxTriangles = 1;
    expectHas(errorOf("quad.obj", tight), {"quad.obj", "2 triangles", "memory"});
}

TEST(Obj, LinesAreCountedAcrossEveryLineEndingAndAMissingLastOne) {
    // \r\n, a lone \r and \n each end a line; a comment is no line's content; the last line
    // needs no terminator. The error on line 6 must say 6, and the same file without it loads.
    const fs::path dir = fs::temp_directory_path() / ("sd_obj_lines_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string head = "v 0 0 0\r\nv 1 0 0\rv 0 1 0\n# f 1 2 9 is a comment\nf 1 2 3\n";
    {
        std::ofstream(dir / "bad.obj", std::ios::binary) << head << "f 1 2 9";
        std::ofstream(dir / "good.obj", std::ios::binary) << head;
    }
    core::Scene scene;
    try {
        core::loadObj(dir / "bad.obj", {});
        ADD_FAILURE() << "bad.obj loaded";
    } catch (const core::Error& e) {
        std::string msg = e.what();
        EXPECT_NE(msg.find("bad.obj:6: f: vertex index 9 out of range (3 defined so far)"), std::string::npos) << msg;
    }
    EXPECT_EQ(core::loadObj(dir / "good.obj", {}).mesh.triangleCount(), 1u);
    fs::remove_all(dir);
}

TEST(Obj, AssimpTestModelsLoadOrAreRefusedNeverCrash) {
    const fs::path dir = "/usr/share/assimp/models/OBJ";
    ASSERT_TRUE(fs::is_directory(dir)) << "install Debian's assimp-testmodels";
    size_t loaded = 0, refused = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() != ".obj") continue;
        core::Scene scene;
        try {
            core::Mesh m = core::mergeObj(scene, core::loadObj(e.path(), {}), std::nullopt);
            EXPECT_GT(m.triangleCount(), 0u) << e.path();
            for (const auto& t : m.triangles)
                for (int k = 0; k < 3; ++k) ASSERT_LT(t[k], m.vertexCount()) << e.path();
            for (uint32_t mat : m.materials) ASSERT_LT(mat, scene.materials.size()) << e.path();
            for (const glm::vec3& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f) << e.path();
            ++loaded;
        } catch (const core::Error& err) {
            std::string msg = err.what();
            // Names the OBJ, or the MTL file next to it where the problem is.
            EXPECT_TRUE(msg.find(e.path().filename().string()) != std::string::npos ||
                        msg.find(".mtl:") != std::string::npos)
                << msg;
            std::printf("  refused: %s\n", msg.c_str());
            EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
            ++refused;
        }
    }
    EXPECT_GE(loaded + refused, 20u);
    EXPECT_GE(loaded, 5u); // the plain boxes and the spider, at least
    std::printf("assimp OBJ models: %zu loaded, %zu refused\n", loaded, refused);
}

TEST(Obj, AssimpInvalidModelsAreRefused) {
    const fs::path dir = "/usr/share/assimp/models/invalid";
    ASSERT_TRUE(fs::is_directory(dir)) << "install Debian's assimp-testmodels";
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
        if (e.path().extension() != ".obj") continue;
        ++n;
        core::Scene scene;
        EXPECT_THROW(core::loadObj(e.path(), {}), core::Error) << e.path();
    }
    EXPECT_EQ(n, 3u); // empty.obj, malformed.obj, malformed2.obj
}

} // namespace
