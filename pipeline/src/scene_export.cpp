// `export`: the world-space triangles both renderers draw, as OBJ + MTL or as glTF 2.0.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/output_file.h"
#include "pipeline/scene_export.h"

namespace pipeline {

namespace fs = std::filesystem;

namespace {

// Nine significant digits: every float32 reads back as itself.
std::string num(float v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", double(v));
    return buf;
}

std::string triple(const glm::vec3& v) { return num(v.x) + " " + num(v.y) + " " + num(v.z); }

// Material names in MTL are whole-line text; ours may hold anything, so the file uses m<index>.
std::string mtlName(size_t index) { return "m" + std::to_string(index); }

// A texture's texels as an RGBA float image, rows flipped to file order (row 0 = top).
core::Image textureImage(const core::Texture& t) {
    core::Image img;
    img.width = t.width;
    img.height = t.height;
    img.channels = {"R", "G", "B", "A"};
    img.pixels.resize(size_t(t.width) * size_t(t.height) * 4);
    for (int y = 0; y < t.height; ++y)
        for (int x = 0; x < t.width; ++x) {
            const glm::vec4& v = t.texel(x, t.height - 1 - y);
            std::memcpy(&img.pixels[(size_t(y) * size_t(t.width) + size_t(x)) * 4], glm::value_ptr(v), sizeof v);
        }
    return img;
}

void exportObj(const core::Scene& s, const fs::path& file) {
    const fs::path mtl = fs::path(file).replace_extension(".mtl");
    auto texFile = [&](size_t i) { return fs::path(file).replace_extension("").string() + "-tex" + std::to_string(i + 1) + ".exr"; };
    std::vector<fs::path> outputs = {file, mtl};
    for (size_t i = 0; i < s.textures.size(); ++i) outputs.push_back(texFile(i));
    core::checkOutputs(outputs, s.inputs);

    std::string obj = "# shadediff export of " + s.file.string() + ": world-space triangles, one 'o' per object\n";
    obj += "mtllib " + mtl.filename().string() + "\n";
    size_t base = 1;
    for (size_t i = 0; i < s.objects.size(); ++i) {
        const core::Mesh& m = s.objects[i].mesh;
        obj += "o object" + std::to_string(i + 1) + "_" + core::toString(s.objects[i].shape) + "\n";
        for (const glm::vec3& p : m.positions) obj += "v " + triple(p) + "\n";
        for (const glm::vec2& t : m.uvs) obj += "vt " + num(t.x) + " " + num(t.y) + "\n";
        for (const glm::vec3& n : m.normals) obj += "vn " + triple(n) + "\n";
        uint32_t current = UINT32_MAX;
        for (size_t t = 0; t < m.triangles.size(); ++t) {
            if (m.materials[t] != current) {
                current = m.materials[t];
                obj += "usemtl " + mtlName(current) + "\n";
            }
            obj += "f";
            for (int k = 0; k < 3; ++k) {
                const std::string idx = std::to_string(base + m.triangles[t][k]);
                obj += " " + idx + "/" + idx + "/" + idx;
            }
            obj += "\n";
        }
        base += m.vertexCount();
    }

    std::string text = "# shadediff export of " + s.file.string() + "\n";
    for (size_t i = 0; i < s.materials.size(); ++i) {
        const core::Material& m = s.materials[i];
        text += "newmtl " + mtlName(i) + "\n# " + m.name + "\n";
        text += "Ka " + triple(m.ambient) + "\nKd " + triple(m.diffuse) + "\nKs " + triple(m.specular) + "\n";
        text += "Ke " + triple(m.emission) + "\nNs " + num(m.shininess) + "\n";
        if (m.texture >= 0) text += "map_Kd " + fs::path(texFile(size_t(m.texture))).filename().string() + "\n";
    }

    core::OutputTransaction tx;
    core::writeTextFile(file, obj);
    core::writeTextFile(mtl, text);
    for (size_t i = 0; i < s.textures.size(); ++i) core::writeImage(textureImage(s.textures[i]), texFile(i));
    tx.commit();
}

// --- glTF

using tinygltf::Value;

Value vecValue(const float* v, int n) {
    Value::Array a;
    for (int i = 0; i < n; ++i) a.push_back(Value(double(v[i])));
    return Value(std::move(a));
}
Value vecValue(const glm::vec3& v) { return vecValue(glm::value_ptr(v), 3); }

std::vector<double> matrixValues(const glm::mat4& m) {
    const float* p = glm::value_ptr(m);
    return std::vector<double>(p, p + 16);
}

// A node transform whose -Z axis points along `dir` (glTF lights shine down their local -Z).
glm::mat4 pointingAlong(const glm::vec3& position, const glm::vec3& dir) {
    glm::vec3 z = -glm::normalize(dir);
    glm::vec3 helper = std::fabs(z.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
    glm::vec3 x = glm::normalize(glm::cross(helper, z));
    glm::vec3 y = glm::cross(z, x);
    glm::mat4 m(1);
    m[0] = glm::vec4(x, 0);
    m[1] = glm::vec4(y, 0);
    m[2] = glm::vec4(z, 0);
    m[3] = glm::vec4(position, 1);
    return m;
}

struct GltfBuilder {
    tinygltf::Model model;
    std::vector<unsigned char>& data() { return model.buffers[0].data; }

    // Appends raw bytes as a buffer view + accessor; returns the accessor's index.
    int add(const void* bytes, size_t size, size_t count, int componentType, int type, int target,
            const std::vector<double>& lo = {}, const std::vector<double>& hi = {}) {
        while (data().size() % 4) data().push_back(0);
        tinygltf::BufferView view;
        view.buffer = 0;
        view.byteOffset = data().size();
        view.byteLength = size;
        view.target = target;
        const auto* b = static_cast<const unsigned char*>(bytes);
        data().insert(data().end(), b, b + size);
        model.bufferViews.push_back(view);
        tinygltf::Accessor acc;
        acc.bufferView = int(model.bufferViews.size() - 1);
        acc.componentType = componentType;
        acc.type = type;
        acc.count = count;
        acc.minValues = lo;
        acc.maxValues = hi;
        model.accessors.push_back(acc);
        return int(model.accessors.size() - 1);
    }
};

void exportGltf(const core::Scene& s, const fs::path& file, bool binary) {
    core::checkOutputs({file}, s.inputs);
    GltfBuilder g;
    tinygltf::Model& model = g.model;
    model.asset.version = "2.0";
    model.asset.generator = "shadediff export";
    model.buffers.emplace_back();
    tinygltf::Scene scene;

    for (const core::Material& m : s.materials) {
        tinygltf::Material gm;
        gm.name = m.name;
        gm.pbrMetallicRoughness.baseColorFactor = {double(m.diffuse.x), double(m.diffuse.y), double(m.diffuse.z), 1.0};
        gm.pbrMetallicRoughness.metallicFactor = 0;
        gm.emissiveFactor = {double(m.emission.x), double(m.emission.y), double(m.emission.z)};
        gm.doubleSided = s.twoSided;
        Value::Object phong;
        phong["ambient"] = vecValue(m.ambient);
        phong["diffuse"] = vecValue(m.diffuse);
        phong["specular"] = vecValue(m.specular);
        phong["emission"] = vecValue(m.emission);
        phong["shininess"] = Value(double(m.shininess));
        phong["texture"] = Value(m.texture); // index into info --json's textures, -1 for none
        Value::Object extras;
        extras["shadediff_phong"] = Value(std::move(phong));
        gm.extras = Value(std::move(extras));
        model.materials.push_back(gm);
    }

    for (size_t i = 0; i < s.objects.size(); ++i) {
        const core::Mesh& m = s.objects[i].mesh;
        tinygltf::Mesh gmesh;
        gmesh.name = "object" + std::to_string(i + 1) + "_" + core::toString(s.objects[i].shape);
        const core::Bounds b = core::meshBounds(m);
        const int pos = g.add(m.positions.data(), m.positions.size() * sizeof(glm::vec3), m.positions.size(),
                              TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER,
                              {double(b.lo.x), double(b.lo.y), double(b.lo.z)}, {double(b.hi.x), double(b.hi.y), double(b.hi.z)});
        const int nrm = g.add(m.normals.data(), m.normals.size() * sizeof(glm::vec3), m.normals.size(),
                              TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER);
        // glTF's texture coordinates have t downwards (origin at the image's top-left): (s, 1 - t).
        std::vector<glm::vec2> uv(m.uvs.size());
        for (size_t k = 0; k < uv.size(); ++k) uv[k] = {m.uvs[k].x, 1.0f - m.uvs[k].y};
        const int tex = g.add(uv.data(), uv.size() * sizeof(glm::vec2), uv.size(), TINYGLTF_COMPONENT_TYPE_FLOAT,
                              TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER);
        // One primitive per material, triangles in the mesh's order within each.
        std::vector<uint32_t> used;
        for (uint32_t mat : m.materials)
            if (std::find(used.begin(), used.end(), mat) == used.end()) used.push_back(mat);
        for (uint32_t mat : used) {
            std::vector<uint32_t> idx;
            for (size_t t = 0; t < m.triangles.size(); ++t)
                if (m.materials[t] == mat) idx.insert(idx.end(), {m.triangles[t].x, m.triangles[t].y, m.triangles[t].z});
            tinygltf::Primitive prim;
            prim.attributes["POSITION"] = pos;
            prim.attributes["NORMAL"] = nrm;
            prim.attributes["TEXCOORD_0"] = tex;
            prim.indices = g.add(idx.data(), idx.size() * sizeof(uint32_t), idx.size(), TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                                 TINYGLTF_TYPE_SCALAR, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
            prim.material = int(mat);
            prim.mode = TINYGLTF_MODE_TRIANGLES;
            gmesh.primitives.push_back(prim);
        }
        model.meshes.push_back(gmesh);
        tinygltf::Node node;
        node.name = gmesh.name;
        node.mesh = int(model.meshes.size() - 1);
        model.nodes.push_back(node);
        scene.nodes.push_back(int(model.nodes.size() - 1));
    }

    tinygltf::Camera cam;
    cam.type = "perspective";
    cam.name = "camera";
    cam.perspective.yfov = double(glm::radians(s.camera.fovy));
    cam.perspective.aspectRatio = double(s.width) / double(s.height);
    cam.perspective.znear = double(s.camera.near);
    cam.perspective.zfar = double(s.camera.far);
    model.cameras.push_back(cam);
    tinygltf::Node camNode;
    camNode.name = "camera";
    camNode.camera = 0;
    camNode.matrix = matrixValues(glm::inverse(s.camera.viewFromWorld()));
    model.nodes.push_back(camNode);
    scene.nodes.push_back(int(model.nodes.size() - 1));

    Value::Array ambient;
    for (size_t i = 0; i < s.lights.size(); ++i) {
        const core::Light& l = s.lights[i];
        if (l.type == core::LightType::Ambient) {
            ambient.push_back(vecValue(l.color));
            continue;
        }
        tinygltf::Light gl;
        gl.name = "light" + std::to_string(i + 1);
        gl.color = {double(l.diffuse.x), double(l.diffuse.y), double(l.diffuse.z)};
        gl.intensity = 1;
        Value::Object phong;
        phong["diffuse"] = vecValue(l.diffuse);
        phong["specular"] = vecValue(l.specular);
        glm::vec3 position = l.position;
        if (l.type == core::LightType::Distant) {
            gl.type = "directional";
            position = glm::vec3(0);
        } else {
            gl.type = l.type == core::LightType::Spot ? "spot" : "point";
            phong["attenuation"] = vecValue(l.attenuation);
        }
        if (l.type == core::LightType::Spot) {
            gl.spot.innerConeAngle = double(glm::radians(l.innerAngle));
            gl.spot.outerConeAngle = double(glm::radians(l.outerAngle));
            phong["inner_angle"] = Value(double(l.innerAngle));
            phong["outer_angle"] = Value(double(l.outerAngle));
            phong["exponent"] = Value(double(l.exponent));
        }
        Value::Object extras;
        extras["shadediff_phong"] = Value(std::move(phong));
        gl.extras = Value(std::move(extras));
        model.lights.push_back(gl);
        tinygltf::Node node;
        node.name = gl.name;
        node.matrix = matrixValues(l.type == core::LightType::Point ? glm::translate(glm::mat4(1), position)
                                                                     : pointingAlong(position, l.direction));
        Value::Object ref;
        ref["light"] = Value(int(model.lights.size() - 1));
        node.extensions["KHR_lights_punctual"] = Value(std::move(ref));
        model.nodes.push_back(node);
        scene.nodes.push_back(int(model.nodes.size() - 1));
    }
    if (!model.lights.empty()) model.extensionsUsed.push_back("KHR_lights_punctual");

    Value::Object sceneExtras;
    sceneExtras["ambient_lights"] = Value(std::move(ambient));
    sceneExtras["background"] = vecValue(s.background);
    sceneExtras["specular_model"] = Value(std::string(core::specularModelName(s.specularModel)));
    sceneExtras["two_sided"] = Value(s.twoSided);
    sceneExtras["image"] = Value(Value::Array{Value(s.width), Value(s.height)});
    scene.extras = Value(std::move(sceneExtras));
    scene.name = s.file.filename().string();
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    // A scene with no triangles has no buffer: glTF requires byteLength >= 1 of every buffer.
    if (!model.buffers.empty() && model.buffers[0].data.empty()) model.buffers.clear();
    // Serialized in memory, then written through our checked, atomic writer: tinygltf's own file
    // writer does not report a failing write (a full disk left a truncated file and exit 0).
    std::ostringstream text;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, text, !binary, binary))
        throw core::Error(file.string() + ": cannot serialize the glTF file", core::kExitEnvironment);
    const std::string bytes = std::move(text).str();
    if (binary && bytes.size() > size_t(UINT32_MAX))
        throw core::Error(file.string() + ": " + std::to_string(bytes.size()) +
                              " bytes is over the 4 GiB a .glb can hold; export to .gltf or .obj",
                          core::kExitBadInput);
    core::writeTextFile(file, bytes);
}

} // namespace

void exportScene(const core::Scene& scene, const fs::path& file) {
    const std::string ext = file.extension().string();
    if (ext == ".obj") return exportObj(scene, file);
    if (ext == ".gltf" || ext == ".glb") return exportGltf(scene, file, ext == ".glb");
    throw core::Error(file.string() + ": unknown export format '" + ext + "' (use .obj, .gltf or .glb)", core::kExitBadInput);
}

} // namespace pipeline
