// The hand-over to other renderers (docs/external.md), checked on every scene in scenes/:
// - info --json's matrices, applied to the exported OBJ's vertices by an independent rasterizer
//   written here, reproduce the ray caster's depth and normal layers;
// - the exported OBJ + MTL, loaded back as a scene, renders the same image (ray and raster);
// - the exported glTF (.gltf and .glb), read back with tinygltf, holds the same triangles,
//   camera and lights.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <cstdlib>
#include <fstream>

#include <sys/wait.h>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <glm/gtc/type_ptr.hpp>

#include "core/input_file.h"
#include "core/scene.h"
#include "core/texture.h"
#include "gl/render.h"
#include "pipeline/scene_export.h"
#include "rt/render.h"
#include "test_support.h"

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

constexpr int kW = 48, kH = 36; // small: a few ms per render

std::vector<fs::path> allScenes() {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(SHADEDIFF_SCENES))
        if (e.path().extension() == ".json") out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

// A folder of this test process's, all removed when the process exits.
fs::path workDir(const std::string& name) {
    static const testutil::TempDir root("export");
    fs::path d = root.path / name;
    fs::create_directories(d);
    return d;
}

core::Scene loadSmall(const fs::path& file) {
    core::Scene s = core::loadScene(file);
    core::setImageSize(s, kW, kH);
    return s;
}

glm::mat4 mat4From(const Json& a) {
    glm::mat4 m;
    float* p = glm::value_ptr(m);
    for (int i = 0; i < 16; ++i) p[i] = a.at(size_t(i)).get<float>();
    return m;
}

// The exported OBJ, read with a parser of its own: positions, normals and faces (v/vt/vn).
struct ObjTriangles {
    std::vector<glm::dvec3> v, n;
    std::vector<std::array<int, 3>> fv, fn;
};
ObjTriangles readObj(const fs::path& file) {
    ObjTriangles o;
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ss(line);
        std::string k;
        ss >> k;
        if (k == "v" || k == "vn") {
            glm::dvec3 p;
            ss >> p.x >> p.y >> p.z;
            (k == "v" ? o.v : o.n).push_back(p);
        } else if (k == "f") {
            std::array<int, 3> a{}, b{};
            for (int c = 0; c < 3; ++c) {
                std::string corner;
                ss >> corner;
                int vi = 0, ti = 0, ni = 0;
                EXPECT_EQ(std::sscanf(corner.c_str(), "%d/%d/%d", &vi, &ti, &ni), 3) << corner;
                a[size_t(c)] = vi - 1;
                b[size_t(c)] = ni - 1;
            }
            o.fv.push_back(a);
            o.fn.push_back(b);
        }
    }
    return o;
}

struct Layers {
    std::vector<double> depth;          // 0: background
    std::vector<glm::dvec3> normal;
    std::vector<bool> trusted;           // no triangle edge or second surface within reach
};

// Projects every triangle with clip = P V p (the JSON's matrices) and samples pixel centres by
// homogeneous rasterization (no clipping needed): at the pixel's NDC point (x, y), the triangle's
// world-space barycentrics are b = w M^-1 (x, y, 1), M the columns (X, Y, W) of the clip-space
// corners and w = 1 / sum(M^-1 (x, y, 1)) the view depth. Inside: every b >= 0, near <= w <= far.
// Keeps the nearest surface per pixel, with the normal interpolated by b and two-sided flipped.
Layers projectAndRasterize(const ObjTriangles& o, const glm::dmat4& clipFromWorld, const glm::dvec3& eye,
                           bool twoSided, double near, double far) {
    Layers L;
    const size_t n = size_t(kW) * kH;
    L.depth.assign(n, 0);
    L.normal.assign(n, glm::dvec3(0));
    L.trusted.assign(n, true);
    std::vector<double> best(n, 1e300), edge(n, 1e300);
    for (size_t t = 0; t < o.fv.size(); ++t) {
        glm::dmat3 M;
        for (int k = 0; k < 3; ++k) {
            const glm::dvec4 c = clipFromWorld * glm::dvec4(o.v[size_t(o.fv[t][size_t(k)])], 1.0);
            M[k] = glm::dvec3(c.x, c.y, c.w);
        }
        if (std::fabs(glm::determinant(M)) < 1e-300) continue; // seen edge-on
        const glm::dmat3 Minv = glm::inverse(M);
        const glm::dvec3 p0 = o.v[size_t(o.fv[t][0])], p1 = o.v[size_t(o.fv[t][1])], p2 = o.v[size_t(o.fv[t][2])];
        const glm::dvec3 ng = glm::cross(p1 - p0, p2 - p0);
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                // The pixel centre's NDC point: x right, y down from the top row.
                const glm::dvec3 q(2.0 * (x + 0.5) / kW - 1.0, 1.0 - 2.0 * (y + 0.5) / kH, 1.0);
                const glm::dvec3 e = Minv * q;
                const double sum = e.x + e.y + e.z;
                if (!(sum > 0)) continue;
                const double w = 1.0 / sum;
                const glm::dvec3 b = e * w;
                const double minB = std::min({b.x, b.y, b.z});
                if (minB < -1e-3 || w < near * (1 - 1e-6) || w > far * (1 + 1e-6)) continue;
                const size_t i = size_t(y) * kW + size_t(x);
                if (minB < 1e-3 || std::fabs(w - near) < 1e-5 * near || std::fabs(w - far) < 1e-5 * far) {
                    if (w < best[i] * (1 + 1e-4)) L.trusted[i] = false; // an edge in front: not judged
                    if (minB < 0) continue;
                }
                if (std::fabs(w - best[i]) < 1e-4 * w) L.trusted[i] = false; // two surfaces tie
                if (w >= best[i]) continue;
                best[i] = w;
                edge[i] = minB;
                glm::dvec3 nn = glm::normalize(b.x * o.n[size_t(o.fn[t][0])] + b.y * o.n[size_t(o.fn[t][1])] +
                                               b.z * o.n[size_t(o.fn[t][2])]);
                const glm::dvec3 P = b.x * p0 + b.y * p1 + b.z * p2;
                if (twoSided && glm::dot(ng, eye - P) < 0) nn = -nn;
                L.depth[i] = w;
                L.normal[i] = nn;
            }
    }
    return L;
}

rt::RenderOptions rayPhong() {
    rt::RenderOptions o;
    o.shading = core::ShadingMode::Phong;
    o.progress = false;
    return o;
}

} // namespace

TEST(SceneExport, InfoJsonMatricesProjectTheExportedVerticesOntoRaysDepthAndNormal) {
    for (const fs::path& file : allScenes()) {
        SCOPED_TRACE(file.filename().string());
        core::Scene scene = loadSmall(file);
        const Json info = Json::parse(pipeline::sceneInfoJson(scene));
        ASSERT_EQ(info.at("version").get<int>(), pipeline::kSceneInfoVersion);
        const fs::path dir = workDir("project-" + file.stem().string());
        pipeline::exportScene(scene, dir / "scene.obj");
        const ObjTriangles obj = readObj(dir / "scene.obj");
        ASSERT_EQ(obj.fv.size(), scene.triangleCount());

        const Json& cam = info.at("camera");
        const glm::dmat4 clipFromWorld =
            glm::dmat4(mat4From(cam.at("clip_from_view"))) * glm::dmat4(mat4From(cam.at("view_from_world")));
        const glm::dvec3 eye(cam.at("eye")[0].get<double>(), cam.at("eye")[1].get<double>(), cam.at("eye")[2].get<double>());
        const Layers mine = projectAndRasterize(obj, clipFromWorld, eye, info.at("shading").at("two_sided").get<bool>(),
                                                cam.at("near").get<double>(), cam.at("far").get<double>());
        const core::Frame ray = rt::render(scene, rayPhong());

        size_t judged = 0, covered = 0, depthBad = 0, normalBad = 0, coverageBad = 0;
        for (size_t i = 0; i < mine.depth.size(); ++i) {
            if (!mine.trusted[i]) continue;
            ++judged;
            const bool hitMine = mine.depth[i] > 0, hitRay = ray.object[i] != 0;
            if (hitMine != hitRay) {
                ++coverageBad;
                continue;
            }
            if (!hitMine) continue;
            ++covered;
            if (std::fabs(mine.depth[i] - double(ray.depth[i])) > 1e-4 * mine.depth[i]) ++depthBad;
            if (glm::length(mine.normal[i] - glm::dvec3(ray.normal[i])) > 1e-4) ++normalBad;
        }
        EXPECT_GT(covered, size_t(kW * kH / 20)) << "the scene should cover part of the image";
        EXPECT_GT(judged, size_t(kW * kH * 8 / 10));
        EXPECT_EQ(coverageBad, 0u);
        EXPECT_EQ(depthBad, 0u) << "of " << covered;
        EXPECT_EQ(normalBad, 0u) << "of " << covered;
    }
}

namespace {

// The scene file with its objects replaced by the exported OBJ (materials come from its MTL).
core::Scene reloadFromObj(const fs::path& original, const fs::path& obj) {
    Json j = Json::parse(core::readInputFile(original, "scene file"), nullptr, true, true);
    j.erase("materials"); // the MTL holds them; the scene's own textures name files elsewhere
    j["objects"] = Json::array({{{"shape", "mesh"}, {"file", obj.filename().string()}, {"normals", "file"}}});
    const fs::path file = obj.parent_path() / "reloaded.json";
    std::ofstream(file) << j.dump(1);
    core::Scene s = core::loadScene(file);
    core::setImageSize(s, kW, kH);
    // MTL carries no sampler state: take it from the original, as a user takes it from info
    // --json (docs/external.md). The exported texture FILE-texN.exr is the original's texture N-1.
    const core::Scene before = core::loadScene(original);
    for (core::Texture& t : s.textures) {
        const size_t at = t.name.rfind("-tex");
        if (at == std::string::npos) continue;
        const size_t n = size_t(std::stoul(t.name.substr(at + 4)));
        if (n < 1 || n > before.textures.size()) continue;
        const core::Texture& o = before.textures[n - 1];
        t.wrapS = o.wrapS;
        t.wrapT = o.wrapT;
        t.minFilter = o.minFilter;
        t.magFilter = o.magFilter;
        t.maxAnisotropy = o.maxAnisotropy;
        t.borderColor = o.borderColor;
        if (!o.mips.empty()) core::buildMipmaps(t);
    }
    return s;
}

void expectSameImage(const core::Frame& a, const core::Frame& b, const char* what) {
    SCOPED_TRACE(what);
    ASSERT_EQ(a.pixelCount(), b.pixelCount());
    size_t differ = 0, covered = 0;
    double worst = 0;
    for (size_t i = 0; i < a.pixelCount(); ++i) {
        covered += a.object[i] != 0;
        if ((a.object[i] != 0) != (b.object[i] != 0)) {
            ++differ;
            continue;
        }
        double d = glm::length(glm::dvec4(a.color[i]) - glm::dvec4(b.color[i]));
        d = std::max(d, std::fabs(double(a.depth[i]) - double(b.depth[i])) / std::max(1.0, double(a.depth[i])));
        d = std::max(d, glm::length(glm::dvec3(a.normal[i]) - glm::dvec3(b.normal[i])));
        worst = std::max(worst, d);
        if (d > 1e-5) ++differ;
    }
    EXPECT_GT(covered, 0u);
    EXPECT_EQ(differ, 0u) << "worst difference " << worst;
}

} // namespace

TEST(SceneExport, ObjRoundTripRendersTheSameImageWithRayAndRaster) {
    for (const fs::path& file : allScenes()) {
        SCOPED_TRACE(file.filename().string());
        const core::Scene scene = loadSmall(file);
        const fs::path dir = workDir("obj-" + file.stem().string());
        pipeline::exportScene(scene, dir / "scene.obj");
        const core::Scene back = reloadFromObj(file, dir / "scene.obj");
        EXPECT_EQ(back.triangleCount(), scene.triangleCount());
        expectSameImage(rt::render(scene, rayPhong()), rt::render(back, rayPhong()), "ray phong");
        gl::RenderOptions g;
        g.shading = core::ShadingMode::Phong;
        expectSameImage(gl::render(scene, g), gl::render(back, g), "raster phong");
    }
}

namespace {

template <class T>
std::vector<T> accessorData(const tinygltf::Model& m, int index) {
    const tinygltf::Accessor& a = m.accessors.at(size_t(index));
    const tinygltf::BufferView& v = m.bufferViews.at(size_t(a.bufferView));
    const auto& data = m.buffers.at(size_t(v.buffer)).data;
    std::vector<T> out(a.count);
    EXPECT_LE(v.byteOffset + a.byteOffset + a.count * sizeof(T), data.size());
    std::memcpy(out.data(), data.data() + v.byteOffset + a.byteOffset, a.count * sizeof(T));
    return out;
}

} // namespace

TEST(SceneExport, GltfRoundTripHoldsTheTrianglesCameraAndLights) {
    for (const fs::path& file : allScenes())
        for (const char* ext : {".gltf", ".glb"}) {
            SCOPED_TRACE(file.filename().string() + ext);
            const core::Scene scene = loadSmall(file);
            const fs::path out = workDir("gltf-" + file.stem().string()) / (std::string("scene") + ext);
            pipeline::exportScene(scene, out);
            tinygltf::Model m;
            tinygltf::TinyGLTF loader;
            std::string err, warn;
            const bool ok = std::string(ext) == ".glb" ? loader.LoadBinaryFromFile(&m, &err, &warn, out.string())
                                                       : loader.LoadASCIIFromFile(&m, &err, &warn, out.string());
            ASSERT_TRUE(ok) << err;
            ASSERT_EQ(m.meshes.size(), scene.objects.size());
            for (size_t i = 0; i < scene.objects.size(); ++i) {
                const core::Mesh& mesh = scene.objects[i].mesh;
                const tinygltf::Mesh& gm = m.meshes[i];
                ASSERT_FALSE(gm.primitives.empty());
                const auto pos = accessorData<glm::vec3>(m, gm.primitives[0].attributes.at("POSITION"));
                const auto nrm = accessorData<glm::vec3>(m, gm.primitives[0].attributes.at("NORMAL"));
                const auto uv = accessorData<glm::vec2>(m, gm.primitives[0].attributes.at("TEXCOORD_0"));
                EXPECT_TRUE(pos == mesh.positions);
                EXPECT_TRUE(nrm == mesh.normals);
                ASSERT_EQ(uv.size(), mesh.uvs.size());
                for (size_t k = 0; k < uv.size(); ++k) {
                    EXPECT_EQ(uv[k].x, mesh.uvs[k].x);
                    EXPECT_NEAR(1.0 - double(uv[k].y), double(mesh.uvs[k].y), 1e-6); // glTF's t runs down
                }
                // Every triangle, with its material, exactly once.
                std::vector<std::array<uint32_t, 4>> want, got;
                for (size_t t = 0; t < mesh.triangleCount(); ++t)
                    want.push_back({mesh.triangles[t].x, mesh.triangles[t].y, mesh.triangles[t].z, mesh.materials[t]});
                for (const tinygltf::Primitive& p : gm.primitives) {
                    const auto idx = accessorData<uint32_t>(m, p.indices);
                    for (size_t k = 0; k + 2 < idx.size(); k += 3) got.push_back({idx[k], idx[k + 1], idx[k + 2], uint32_t(p.material)});
                }
                std::sort(want.begin(), want.end());
                std::sort(got.begin(), got.end());
                EXPECT_TRUE(want == got);
            }
            ASSERT_EQ(m.materials.size(), scene.materials.size());
            for (size_t k = 0; k < scene.materials.size(); ++k)
                EXPECT_EQ(m.materials[k].extras.Get("shadediff_phong").Get("shininess").GetNumberAsDouble(),
                          double(scene.materials[k].shininess));
            // The camera node's matrix is the inverse of the view matrix.
            ASSERT_EQ(m.cameras.size(), 1u);
            EXPECT_NEAR(m.cameras[0].perspective.yfov, glm::radians(double(scene.camera.fovy)), 1e-6);
            EXPECT_NEAR(m.cameras[0].perspective.aspectRatio, double(kW) / kH, 1e-12);
            size_t lights = 0;
            for (const core::Light& l : scene.lights) lights += l.type != core::LightType::Ambient;
            ASSERT_EQ(m.lights.size(), lights);
            for (const tinygltf::Node& node : m.nodes) {
                if (node.camera >= 0) {
                    glm::dmat4 camFromWorld(1);
                    for (int k = 0; k < 16; ++k) glm::value_ptr(camFromWorld)[k] = node.matrix.at(size_t(k));
                    const glm::dmat4 id = camFromWorld * glm::dmat4(scene.camera.viewFromWorld());
                    for (int c = 0; c < 4; ++c)
                        for (int r = 0; r < 4; ++r) EXPECT_NEAR(id[c][r], c == r ? 1.0 : 0.0, 1e-5);
                }
                if (!node.extensions.count("KHR_lights_punctual")) continue;
                const int li = node.extensions.at("KHR_lights_punctual").Get("light").GetNumberAsInt();
                const tinygltf::Light& gl = m.lights.at(size_t(li));
                // Find the scene light of that name ("lightN", N = index + 1).
                const core::Light& l = scene.lights.at(size_t(std::stoi(gl.name.substr(5)) - 1));
                // A glTF light shines down its node's -Z.
                const glm::dvec3 minusZ(-node.matrix.at(8), -node.matrix.at(9), -node.matrix.at(10));
                if (l.type != core::LightType::Point) {
                    EXPECT_NEAR(glm::length(minusZ - glm::dvec3(l.direction)), 0, 1e-6);
                }
                if (l.type != core::LightType::Distant) {
                    EXPECT_EQ(node.matrix.at(12), double(l.position.x));
                    EXPECT_EQ(node.matrix.at(13), double(l.position.y));
                    EXPECT_EQ(node.matrix.at(14), double(l.position.z));
                }
                if (l.type == core::LightType::Spot) {
                    EXPECT_EQ(gl.type, "spot");
                    EXPECT_NEAR(std::cos(gl.spot.outerConeAngle), double(l.cosOuter), 1e-6);
                }
            }
        }
}

// A write that fails part-way (a file-size limit standing for a full disk) is exit 3 in every
// format, and the previous export is kept byte for byte (tinygltf's own file writer reported
// success over a truncated file).
TEST(SceneExport, FailingWriteKeepsThePreviousExport) {
    const fs::path scene = fs::path(SHADEDIFF_SCENES) / "obj-model.json";
    for (const char* name : {"kept.gltf", "kept.glb", "kept.obj"}) {
        SCOPED_TRACE(name);
        const fs::path dir = workDir(std::string("fail-") + name);
        const fs::path out = dir / name;
        const std::string run = std::string(SHADEDIFF_EXE) + " export " + scene.string() + " -o " + out.string();
        ASSERT_EQ(std::system(run.c_str()), 0);
        const std::string before = core::readInputFile(out, "export");
        ASSERT_GT(before.size(), 20u * 1024u);
        const int status = std::system(("ulimit -f 20; " + run + " 2>" + (dir / "err.txt").string()).c_str());
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 3) << core::readInputFile(dir / "err.txt", "stderr");
        EXPECT_EQ(core::readInputFile(out, "export"), before);
    }
}

// An empty scene exports as valid glTF: no zero-length buffer (the schema's byteLength >= 1).
TEST(SceneExport, EmptySceneIsValidGltf) {
    const fs::path dir = workDir("empty");
    std::ofstream(dir / "empty.json") << R"({ "camera": { "eye": [0, 0, 5], "target": [0, 0, 0] }, "objects": [] })";
    pipeline::exportScene(core::loadScene(dir / "empty.json"), dir / "empty.gltf");
    const Json j = Json::parse(core::readInputFile(dir / "empty.gltf", "export"));
    for (const Json& b : j.value("buffers", Json::array())) EXPECT_GE(b.at("byteLength").get<long>(), 1);
    EXPECT_FALSE(j.contains("buffers") && j.at("buffers").empty());
}

namespace {

// One light of each type for LightTypes.EveryTypeIsHandledEverywhere, as the scene format writes
// it, and the glTF light type export gives it ("" for ambient, which goes to the scene's extras).
// No default: a light type added to core::LightType fails to build here until it has an example.
struct LightExample {
    const char* json;
    const char* gltfType;
};
LightExample lightExample(core::LightType t) {
    switch (t) {
    case core::LightType::Ambient: return {R"({ "type": "ambient", "color": [0.3, 0.3, 0.3] })", ""};
    case core::LightType::Point:
        return {R"({ "type": "point", "position": [1.5, 2, 2], "attenuation": [1, 0.1, 0] })", "point"};
    case core::LightType::Spot:
        return {R"({ "type": "spot", "position": [0, 3, 1], "direction": [0, -1, -0.3], "inner_angle": 15,
                     "outer_angle": 30, "exponent": 2 })",
                "spot"};
    case core::LightType::Distant: return {R"({ "type": "distant", "direction": [-1, -1, -1] })", "directional"};
    }
    return {"", ""};
}

} // namespace

// The check docs/architecture.md names for a new light type: every entry of core::kLightTypeNames,
// alone on a sphere over a plane, through each place that handles light types: the scene loader
// (name -> type), info --json (its name), the glTF export (KHR_lights_punctual, or the ambient
// extras), the ray caster (core::lightFactor) and the rasterizer (lightTypeCode and the GLSL
// shading): both images lit, and the same light within 2% (a type the GLSL shades as another fails).
TEST(LightTypes, EveryTypeIsHandledEverywhere) {
    for (const auto& entry : core::kLightTypeNames) {
        SCOPED_TRACE(entry.name);
        const std::string text = std::string(R"({
  "image": { "width": 32, "height": 24, "background": [0, 0, 0] },
  "camera": { "eye": [0, 1.5, 4], "target": [0, 0, 0], "fovy": 45 },
  "materials": { "m": { "ambient": [0.5, 0.5, 0.5], "diffuse": [0.7, 0.7, 0.7], "specular": [0.5, 0.5, 0.5],
                        "shininess": 8 } },
  "lights": [ )") + lightExample(entry.value).json + R"( ],
  "objects": [
    { "shape": "sphere", "center": [0, 0, 0], "radius": 1, "segments": 32, "rings": 16, "material": "m" },
    { "shape": "plane", "size": [6, 6], "subdivisions": [4, 4], "material": "m", "transform": { "translate": [0, -1, 0] } }
  ]
})";
        const fs::path dir = workDir(std::string("light-") + entry.name);
        const core::Scene scene = core::loadSceneFromText(text, "light.json", dir);
        ASSERT_EQ(scene.lights.size(), 1u);
        EXPECT_EQ(scene.lights[0].type, entry.value);

        const Json info = Json::parse(pipeline::sceneInfoJson(scene));
        EXPECT_EQ(info.at("lights").at(0).at("type").get<std::string>(), entry.name);

        pipeline::exportScene(scene, dir / "scene.gltf");
        tinygltf::Model m;
        tinygltf::TinyGLTF loader;
        std::string err, warn;
        ASSERT_TRUE(loader.LoadASCIIFromFile(&m, &err, &warn, (dir / "scene.gltf").string())) << err;
        const std::string gltfType = lightExample(entry.value).gltfType;
        if (gltfType.empty()) {
            EXPECT_TRUE(m.lights.empty());
            ASSERT_FALSE(m.scenes.empty());
            EXPECT_EQ(m.scenes[0].extras.Get("ambient_lights").ArrayLen(), 1u);
        } else {
            ASSERT_EQ(m.lights.size(), 1u);
            EXPECT_EQ(m.lights[0].type, gltfType);
        }

        const core::Frame ray = rt::render(scene, rayPhong());
        gl::RenderOptions g;
        g.shading = core::ShadingMode::Phong;
        const core::Frame raster = gl::render(scene, g);
        ASSERT_EQ(ray.pixelCount(), raster.pixelCount());
        double sumRay = 0, sumRaster = 0;
        for (size_t i = 0; i < ray.pixelCount(); ++i)
            if (ray.object[i] != 0 && raster.object[i] == ray.object[i])
                for (int c = 0; c < 3; ++c) {
                    sumRay += double(ray.color[i][c]);
                    sumRaster += double(raster.color[i][c]);
                }
        EXPECT_GT(sumRay, 1.0) << "the ray caster leaves the scene dark";
        EXPECT_NEAR(sumRaster / sumRay, 1.0, 0.02) << "ray " << sumRay << ", raster " << sumRaster;
    }
}
