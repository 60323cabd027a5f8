// The shading modes on meshes: phong converges to exact under tessellation; gouraud is the
// barycentric interpolation of the vertex shading; flat and phong evaluate the model per pixel
// with the face / interpolated normal; two-sided lighting flips by the triangle's winding.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "rt/render.h"
#include "rt_reference.h"

namespace {

core::Scene litScene(int w, int h) {
    core::Scene s = rtref::baseScene(w, h);
    s.lights.push_back(rtref::ambientLight({0.1f, 0.1f, 0.1f}));
    s.lights.push_back(rtref::pointLight({2, 3, 4}));
    s.lights.push_back(rtref::spotLight({-1, 1, 4}, {0, 0, 0}, 10, 30, 1));
    s.lights.push_back(rtref::distantLight({1, -1, -1}));
    return s;
}

rt::RenderOptions mode(core::ShadingMode m) {
    rt::RenderOptions o;
    o.shading = m;
    o.progress = false;
    return o;
}

TEST(RayModes, PhongConvergesToExactWithTessellation) {
    const int w = 96, h = 80;
    core::Scene s = litScene(w, h);
    s.objects.push_back(rtref::sphereObject(glm::mat4(1)));
    core::Frame exact = rt::render(s, mode(core::ShadingMode::Exact));
    const core::AnalyticSphere sph = *s.objects[0].sphere;
    std::vector<double> errors;
    for (int level = 0; level < 5; ++level) {
        int segments = 8 << level, rings = 4 << level;
        s.objects[0] = rtref::sphereObject(glm::mat4(1), segments, rings);
        core::Frame phong = rt::render(s, mode(core::ShadingMode::Phong));
        double sum = 0;
        int n = 0;
        for (int y = 0; y < h; ++y) {
            for (int x = 0; x < w; ++x) {
                size_t i = size_t(y) * w + x;
                bool interior = true;
                for (int c = 0; c < 4 && interior; ++c)
                    interior = rtref::hitSphere(sph, rtref::cameraRay(s.camera, w, h, x + (c & 1), y + (c >> 1))).has_value();
                if (!interior || phong.object[i] != 1) continue;
                for (int k = 0; k < 3; ++k) sum += std::abs(double(phong.color[i][k]) - exact.color[i][k]);
                ++n;
            }
        }
        ASSERT_GT(n, 1000);
        errors.push_back(sum / (3.0 * n));
    }
    for (size_t l = 1; l < errors.size(); ++l)
        EXPECT_LT(errors[l], errors[l - 1]) << "level " << l << ": " << errors[l] << " vs " << errors[l - 1];
    EXPECT_LT(errors.back(), 0.1 * errors.front());
    EXPECT_LT(errors.back(), 2e-3);
}

// One triangle with three different vertex normals, big in the view.
core::Object triangleObject() {
    core::Object obj;
    obj.shape = core::Shape::Mesh;
    core::Mesh& m = obj.mesh;
    m.positions = {{-1.5f, -1.2f, 0.0f}, {1.5f, -1.0f, 0.3f}, {0.0f, 1.4f, -0.2f}};
    m.normals = {glm::normalize(glm::vec3(0.3f, 0.1f, 1)), glm::normalize(glm::vec3(-0.2f, 0.3f, 1)),
                 glm::normalize(glm::vec3(0, -0.4f, 1))};
    m.uvs = {{0, 0}, {1, 0}, {0.5f, 1}};
    m.triangles = {{0, 1, 2}};
    m.materials = {0};
    core::computeFaceNormals(m);
    obj.material = 0;
    return obj;
}

enum class Expect { Gouraud, Phong, Flat };

// Renders the triangle in `m` and compares every pixel well inside it with the reference built here.
void checkTriangle(core::Scene s, core::ShadingMode m, Expect e) {
    core::Frame f = rt::render(s, mode(m));
    const core::Mesh& mesh = s.objects[0].mesh;
    const core::Material& mat = s.materials[0];
    glm::dvec3 p[3], n[3];
    for (int k = 0; k < 3; ++k) p[k] = glm::dvec3(mesh.positions[size_t(k)]), n[k] = glm::dvec3(mesh.normals[size_t(k)]);
    glm::dvec3 ng = glm::cross(p[1] - p[0], p[2] - p[0]); // the spec's Ng from the winding
    double worst = 0;
    int counted = 0;
    for (int y = 0; y < s.height; ++y) {
        for (int x = 0; x < s.width; ++x) {
            rtref::DRay r = rtref::cameraRay(s.camera, s.width, s.height, x + 0.5, y + 0.5);
            auto hit = rtref::hitTriangle(r, p[0], p[1], p[2]);
            if (!hit || std::min({hit->b0, hit->b1, hit->b2}) < 0.01) continue;
            glm::dvec3 P = r.o + hit->t * r.d;
            glm::dvec3 V = glm::normalize(r.o - P);
            bool back = s.twoSided && glm::dot(ng, V) < 0;
            double b[3] = {hit->b0, hit->b1, hit->b2};
            glm::dvec3 ref(0);
            if (e == Expect::Gouraud) {
                for (int k = 0; k < 3; ++k) {
                    glm::dvec3 Vk = glm::normalize(r.o - p[k]);
                    ref += b[k] * rtref::shadeRef(s, mat, p[k], back ? -n[k] : n[k], Vk).total();
                }
            } else {
                glm::dvec3 N = e == Expect::Flat ? glm::normalize(ng) : glm::normalize(b[0] * n[0] + b[1] * n[1] + b[2] * n[2]);
                ref = rtref::shadeRef(s, mat, P, back ? -N : N, V).total();
            }
            glm::vec4 got = f.color[size_t(y) * s.width + x];
            for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(got[k]) - ref[k]));
            ++counted;
        }
    }
    EXPECT_GT(counted, 1000);
    EXPECT_LE(worst, 2e-5) << counted << " pixels";
}

TEST(RayModes, GouraudIsTheBarycentricInterpolationOfVertexShading) {
    core::Scene s = litScene(80, 64);
    s.objects.push_back(triangleObject());
    checkTriangle(s, core::ShadingMode::Gouraud, Expect::Gouraud);
}

TEST(RayModes, GouraudBackFaceUsesTheBackResult) {
    core::Scene s = litScene(80, 64);
    s.camera.eye = {0.3f, 0.2f, -5}; // behind the triangle: dot(Ng, V) < 0
    s.lights.push_back(rtref::pointLight({0, 1, -4}));
    s.objects.push_back(triangleObject());
    checkTriangle(s, core::ShadingMode::Gouraud, Expect::Gouraud);
    s.twoSided = false; // then back faces keep their normals
    checkTriangle(s, core::ShadingMode::Gouraud, Expect::Gouraud);
}

// The two-sided rule is written in both of the ray caster's triangle paths: the packet path
// (untextured phong and flat) and the one-by-one path (a textured material; white, so the shading
// is the untextured one). From behind, each must flip N (and keep it when one-sided).
TEST(RayModes, BackFacesFlipInThePacketAndTheOneByOnePath) {
    core::Scene s = litScene(80, 64);
    s.camera.eye = {0.3f, 0.2f, -5};
    s.lights.push_back(rtref::pointLight({0, 1, -4}));
    s.objects.push_back(triangleObject());
    for (bool textured : {false, true}) {
        rtref::useOneByOnePath(s, textured);
        for (bool twoSided : {true, false}) {
            SCOPED_TRACE(std::string(textured ? "one by one" : "packet") + (twoSided ? ", two-sided" : ", one-sided"));
            s.twoSided = twoSided;
            checkTriangle(s, core::ShadingMode::Phong, Expect::Phong);
            checkTriangle(s, core::ShadingMode::Flat, Expect::Flat);
        }
    }
}

// The analytic one-by-one path (a textured sphere: core::orientNormal) and the packet path (an
// untextured one) on a sphere cut by the near plane: its inside faces the viewer when two-sided.
TEST(RayModes, AnInsideSeenThroughTheNearPlaneFlipsInBothSpherePaths) {
    core::Scene s = rtref::nearCutSphereScene();
    const size_t centre = size_t(16) * 32 + 16;
    for (bool textured : {false, true}) {
        rtref::useOneByOnePath(s, textured);
        for (bool twoSided : {true, false}) {
            s.twoSided = twoSided;
            const core::Frame f = rt::render(s, mode(core::ShadingMode::Exact));
            EXPECT_GT(f.depth[centre], 2.0f) << textured; // the back of the sphere, beyond the cut
            EXPECT_NEAR(f.normal[centre].z, twoSided ? 1.0f : -1.0f, 0.01f) << (textured ? "textured" : "untextured");
        }
    }
}

TEST(RayModes, PhongAndFlatEvaluatePerPixel) {
    core::Scene s = litScene(80, 64);
    s.objects.push_back(triangleObject());
    checkTriangle(s, core::ShadingMode::Phong, Expect::Phong);
    checkTriangle(s, core::ShadingMode::Exact, Expect::Phong); // exact on a mesh is phong
    checkTriangle(s, core::ShadingMode::Flat, Expect::Flat);
    s.camera.eye = {0.3f, 0.2f, -5};
    checkTriangle(s, core::ShadingMode::Phong, Expect::Phong);
    checkTriangle(s, core::ShadingMode::Flat, Expect::Flat);
}

TEST(RayModes, GouraudWithTextureUsesSeparateSpecular) {
    // E + A * T(uv) + S: a constant texture T scales ambient and diffuse, never specular or emission.
    core::Scene s = litScene(64, 48);
    s.objects.push_back(triangleObject());
    core::Frame plain = rt::render(s, mode(core::ShadingMode::Gouraud));
    core::Texture tex;
    tex.name = "grey";
    tex.width = tex.height = 2;
    tex.texels.assign(4, glm::vec4(0.25f, 0.5f, 0.75f, 1));
    s.textures.push_back(tex);
    s.materials[0].texture = 0;
    core::Frame textured = rt::render(s, mode(core::ShadingMode::Gouraud));
    int counted = 0;
    for (size_t i = 0; i < plain.pixelCount(); ++i) {
        if (plain.object[i] != 1) continue;
        ++counted;
        EXPECT_EQ(textured.specular[i], plain.specular[i]);
        EXPECT_EQ(textured.emission[i], plain.emission[i]);
        for (int k = 0; k < 3; ++k) {
            float t = tex.texels[0][k];
            EXPECT_NEAR(textured.ambient[i][k], plain.ambient[i][k] * t, 1e-6f);
            EXPECT_NEAR(textured.diffuse[i][k], plain.diffuse[i][k] * t, 1e-6f);
        }
    }
    EXPECT_GT(counted, 500);
}

} // namespace
