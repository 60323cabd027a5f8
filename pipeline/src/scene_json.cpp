// The resolved scene as the versioned JSON of `info --json` (schema: docs/schema/).
#include <nlohmann/json.hpp>

#include <glm/gtc/type_ptr.hpp>

#include "pipeline/scene_export.h"
#include "rt/embree_scene.h"

namespace pipeline {

namespace {

using Json = nlohmann::ordered_json;

Json vec(const glm::vec3& v) { return Json::array({double(v.x), double(v.y), double(v.z)}); }
Json vec(const glm::vec4& v) { return Json::array({double(v.x), double(v.y), double(v.z), double(v.w)}); }

template <int N>
Json matrix(const glm::mat<N, N, float>& m) {
    Json a = Json::array();
    const float* p = glm::value_ptr(m);
    for (int i = 0; i < N * N; ++i) a.push_back(double(p[i]));
    return a;
}

Json lightJson(const core::Light& l) {
    Json j;
    j["type"] = core::nameOf(core::kLightTypeNames, l.type);
    if (l.type == core::LightType::Ambient) {
        j["color"] = vec(l.color);
        return j;
    }
    if (l.type != core::LightType::Distant) j["position"] = vec(l.position);
    if (l.type != core::LightType::Point) j["direction"] = vec(l.direction);
    j["diffuse"] = vec(l.diffuse);
    j["specular"] = vec(l.specular);
    if (l.type != core::LightType::Distant) j["attenuation"] = vec(l.attenuation);
    if (l.type == core::LightType::Spot) {
        j["inner_angle"] = double(l.innerAngle);
        j["outer_angle"] = double(l.outerAngle);
        j["cos_inner"] = double(l.cosInner);
        j["cos_outer"] = double(l.cosOuter);
        j["exponent"] = double(l.exponent);
    }
    return j;
}

Json parameterValue(const core::ShapeParameter& p) {
    if (!p.text.empty() || p.numbers.empty()) return p.text;
    if (p.isBool) return p.numbers[0] != 0;
    if (p.numbers.size() == 1) return p.numbers[0];
    Json a = Json::array();
    if (p.columns <= 0) {
        for (double v : p.numbers) a.push_back(v);
        return a;
    }
    for (size_t r = 0; r + size_t(p.columns) <= p.numbers.size(); r += size_t(p.columns)) {
        Json row = Json::array();
        for (int c = 0; c < p.columns; ++c) row.push_back(p.numbers[r + size_t(c)]);
        a.push_back(row);
    }
    return a;
}

Json objectJson(const core::Object& o, size_t index) {
    Json j;
    j["id"] = index + 1;
    j["shape"] = core::toString(o.shape);
    Json params = Json::object();
    for (const core::ShapeParameter& p : core::shapeParameters(o)) params[p.key] = parameterValue(p);
    j["parameters"] = params;
    j["world_from_object"] = matrix(o.worldFromObject);
    // The normals' matrix: the inverse transpose of the transform's upper 3x3 (renormalize after).
    j["normal_matrix"] = matrix(glm::mat3(glm::transpose(glm::inverse(glm::dmat3(o.worldFromObject)))));
    j["triangles"] = o.mesh.triangleCount();
    j["vertices"] = o.mesh.vertexCount();
    j["material"] = o.material >= 0 ? Json(o.material) : Json(nullptr);
    std::vector<bool> used;
    for (uint32_t m : o.mesh.materials) {
        if (m >= used.size()) used.resize(m + 1, false);
        used[m] = true;
    }
    Json mats = Json::array();
    for (size_t m = 0; m < used.size(); ++m)
        if (used[m]) mats.push_back(m);
    j["materials"] = mats;
    j["reference_geometry"] = rt::toString(rt::referenceGeometry(o));
    return j;
}

} // namespace

std::string sceneInfoJson(const core::Scene& s) {
    Json j;
    j["format"] = "shadediff-scene-info";
    j["version"] = kSceneInfoVersion;
    j["scene"] = s.file.string();
    j["image"] = {{"width", s.width}, {"height", s.height}, {"background", vec(s.background)}};
    const core::Camera& c = s.camera;
    const float aspect = float(s.width) / float(s.height);
    j["camera"] = {{"eye", vec(c.eye)},
                   {"target", vec(c.target)},
                   {"up", vec(c.up)},
                   {"fovy", double(c.fovy)},
                   {"near", double(c.near)},
                   {"far", double(c.far)},
                   {"aspect", double(aspect)},
                   {"forward", vec(c.forward())},
                   {"view_from_world", matrix(c.viewFromWorld())},
                   {"clip_from_view", matrix(c.clipFromView(aspect))}};
    j["shading"] = {{"specular_model", core::specularModelName(s.specularModel)},
                    {"two_sided", s.twoSided}};
    Json lights = Json::array();
    for (const core::Light& l : s.lights) lights.push_back(lightJson(l));
    j["lights"] = lights;
    Json materials = Json::array();
    for (const core::Material& m : s.materials)
        materials.push_back({{"name", m.name},
                             {"ambient", vec(m.ambient)},
                             {"diffuse", vec(m.diffuse)},
                             {"specular", vec(m.specular)},
                             {"emission", vec(m.emission)},
                             {"shininess", double(m.shininess)},
                             {"texture", m.texture >= 0 ? Json(m.texture) : Json(nullptr)}});
    j["materials"] = materials;
    Json textures = Json::array();
    for (const core::Texture& t : s.textures)
        textures.push_back({{"name", t.name},
                            {"width", t.width},
                            {"height", t.height},
                            {"wrap_s", core::wrapName(t.wrapS)},
                            {"wrap_t", core::wrapName(t.wrapT)},
                            {"min_filter", core::filterName(t.minFilter)},
                            {"mag_filter", core::filterName(t.magFilter)},
                            {"max_anisotropy", double(t.maxAnisotropy)},
                            {"levels", 1 + int(t.mips.size())},
                            {"border_color", vec(t.borderColor)},
                            {"colorspace", t.colorSpace == core::ColorSpace::Srgb ? "srgb" : "linear"}});
    j["textures"] = textures;
    Json objects = Json::array();
    for (size_t i = 0; i < s.objects.size(); ++i) objects.push_back(objectJson(s.objects[i], i));
    j["objects"] = objects;
    const core::Bounds b = s.worldBounds();
    j["bounds"] = b.empty() ? Json(nullptr) : Json({{"lo", vec(b.lo)}, {"hi", vec(b.hi)}});
    j["triangles"] = s.triangleCount();
    j["vertices"] = s.vertexCount();
    return j.dump(2) + "\n";
}

} // namespace pipeline
