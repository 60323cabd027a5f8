#pragma once
// The local shading model of docs/shading-model.md, written once in C++. The GLSL twin lives in
// raster/src/shaders; tests hold the two renderers' images against each other.
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/enum_names.h"

namespace core {

enum class LightType { Ambient, Point, Spot, Distant };
// A light type's place in kLightTypeNames. The switch has no default: a type added to the enum and
// not here fails the build (-Werror=switch is on for every target, CMakeLists.txt), and so does
// every other switch over LightType. docs/architecture.md lists the files a new type touches; the
// table-driven test LightTypes.EveryTypeIsHandledEverywhere (tests/pipe_scene_export_test.cpp)
// runs each entry of the table through them.
constexpr int lightTypeIndex(LightType t) {
    switch (t) {
    case LightType::Ambient: return 0;
    case LightType::Point: return 1;
    case LightType::Spot: return 2;
    case LightType::Distant: return 3;
    }
    return -1;
}
inline constexpr EnumName<LightType> kLightTypeNames[] = {
    {LightType::Ambient, "ambient"}, {LightType::Point, "point"}, {LightType::Spot, "spot"}, {LightType::Distant, "distant"}};
inline constexpr int kLightTypeCount = int(std::size(kLightTypeNames));
static_assert([] {
    for (int i = 0; i < kLightTypeCount; ++i)
        if (lightTypeIndex(kLightTypeNames[i].value) != i) return false;
    return true;
}(), "kLightTypeNames must list every LightType once, in lightTypeIndex order");
// The enum's values count from 0 and lightTypeIndex handles each: the value after the table's last
// entry must be no type, so a type added to the enum (and to the switch) and not to the table fails.
static_assert(lightTypeIndex(LightType(kLightTypeCount)) == -1, "kLightTypeNames lacks a LightType");
enum class SpecularModel { Phong, BlinnPhong };
inline constexpr EnumName<SpecularModel> kSpecularModelNames[] = {{SpecularModel::Phong, "phong"},
                                                                  {SpecularModel::BlinnPhong, "blinn-phong"}};
inline const char* specularModelName(SpecularModel m) { return nameOf(kSpecularModelNames, m); }

// Where the model is evaluated (docs/shading-model.md, "Shading modes"). Exact is ray-only.
enum class ShadingMode { Exact, Phong, Gouraud, Flat };
inline constexpr EnumName<ShadingMode> kShadingModeNames[] = {
    {ShadingMode::Exact, "exact"}, {ShadingMode::Phong, "phong"}, {ShadingMode::Gouraud, "gouraud"}, {ShadingMode::Flat, "flat"}};
inline const char* toString(ShadingMode mode) { return nameOf(kShadingModeNames, mode); }
ShadingMode parseShadingMode(const std::string& name); // throws core::Error (exit 2) on other names

struct Light {
    LightType type = LightType::Point;
    glm::vec3 color{0};         // ambient lights only: Ia (already multiplied by intensity)
    glm::vec3 position{0};      // point, spot: world space
    glm::vec3 direction{0, -1, 0}; // spot, distant: unit, the direction the light travels, world space
    glm::vec3 diffuse{1};       // Id (already multiplied by intensity)
    glm::vec3 specular{1};      // Is (already multiplied by intensity)
    glm::vec3 attenuation{1, 0, 0}; // kc, kl, kq: att = 1 / (kc + kl d + kq d^2)
    float innerAngle = 0;       // spot: degrees
    float outerAngle = 0;       // spot: degrees
    float cosInner = 1;         // spot: cos(innerAngle), filled by the loader
    float cosOuter = 1;         // spot: cos(outerAngle), filled by the loader
    float exponent = 0;         // spot: fixed-function exponent e
};

// Fills cosInner/cosOuter from the angles and normalizes direction. Call after editing a light.
void finalizeLight(Light& light);

// The four partial sums of the model; they add up to the total exactly (by construction).
struct Components {
    glm::vec3 ambient{0};
    glm::vec3 diffuse{0};
    glm::vec3 specular{0};
    glm::vec3 emission{0};
    glm::vec3 total() const { return emission + ambient + diffuse + specular; }
};

// What the model needs at one surface point. Colours are the material's, with the texture already
// applied to ka and kd where the mode wants it (ka' and kd' of the spec).
struct SurfacePoint {
    glm::vec3 position{0}; // P, world space
    glm::vec3 normal{0};   // N, unit, world space, after the two-sided flip
    glm::vec3 toEye{0};    // V = normalize(eye - P)
    glm::vec3 ka{0}, kd{0}, ks{0}, ke{0};
    float shininess = 0;
};

// One light's attenuation times cone factor at P (1 for distant, 0 for ambient lights);
// also returns L (unit, towards the light). Exposed for tests and for the Gouraud path.
float lightFactor(const Light& light, const glm::vec3& position, glm::vec3& toLight);

// The spec's cone factor for a spot light given c = dot(-L, D).
float spotFactor(const Light& light, float cosAngle);

// Evaluates I = ke + sum(ka' Ia) + sum(att * spot * (diffuse + specular)) at one point.
Components shade(std::span<const Light> lights, SpecularModel model, const SurfacePoint& p);

// The two-sided rule: the shading normal to use given the interpolated normal N, the geometric
// normal Ng (any length, from the triangle's winding) and V. Negates N when twoSided and the
// surface faces away from the viewer (dot(Ng, V) < 0).
glm::vec3 orientNormal(const glm::vec3& n, const glm::vec3& ng, const glm::vec3& toEye, bool twoSided);

} // namespace core
