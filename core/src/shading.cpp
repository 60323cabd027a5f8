#include "core/shading.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace core {

ShadingMode parseShadingMode(const std::string& name) {
    if (const ShadingMode* m = valueOf(kShadingModeNames, name)) return *m;
    std::string list;
    for (const std::string& n : namesOf(kShadingModeNames)) list += (list.empty() ? "" : ", ") + n;
    fail("unknown shading mode '" + name + "' (allowed: " + list + ")");
}

void finalizeLight(Light& light) {
    if (light.type == LightType::Spot || light.type == LightType::Distant) {
        float len = glm::length(light.direction);
        if (len > 0) light.direction /= len;
    }
    if (light.type == LightType::Spot) {
        light.cosInner = std::cos(glm::radians(light.innerAngle));
        light.cosOuter = std::cos(glm::radians(light.outerAngle));
    }
}

float spotFactor(const Light& light, float c) {
    float spot;
    if (c < light.cosOuter) {
        return 0.0f;
    } else if (c >= light.cosInner) {
        spot = 1.0f; // also the hard-edged cone when inner == outer
    } else {
        spot = (c - light.cosOuter) / (light.cosInner - light.cosOuter); // linear in the cosine
    }
    if (light.exponent > 0) spot *= std::pow(c, light.exponent); // c >= cosOuter >= 0 here
    return spot;
}

float lightFactor(const Light& light, const glm::vec3& position, glm::vec3& toLight) {
    switch (light.type) {
    case LightType::Ambient:
        toLight = glm::vec3(0);
        return 0.0f;
    case LightType::Distant:
        toLight = -light.direction;
        return 1.0f;
    case LightType::Point:
    case LightType::Spot: {
        glm::vec3 d = light.position - position;
        float dist = glm::length(d);
        toLight = dist > 0 ? d / dist : glm::vec3(0);
        const glm::vec3& k = light.attenuation;
        float att = 1.0f / (k.x + k.y * dist + k.z * dist * dist);
        if (light.type == LightType::Point) return att;
        return att * spotFactor(light, glm::dot(-toLight, light.direction));
    }
    }
    return 0.0f;
}

Components shade(std::span<const Light> lights, SpecularModel model, const SurfacePoint& p) {
    Components out;
    out.emission = p.ke;
    for (const Light& light : lights) {
        if (light.type == LightType::Ambient) {
            out.ambient += p.ka * light.color;
            continue;
        }
        glm::vec3 L;
        float factor = lightFactor(light, p.position, L);
        if (factor == 0.0f) continue; // outside the cone: contributes exactly 0
        float nDotL = glm::dot(p.normal, L);
        glm::vec3 diffuse = p.kd * light.diffuse * std::max(nDotL, 0.0f);
        float base;
        if (model == SpecularModel::Phong) {
            glm::vec3 r = 2.0f * nDotL * p.normal - L;
            base = glm::dot(r, p.toEye);
        } else {
            glm::vec3 h = glm::normalize(L + p.toEye);
            base = glm::dot(p.normal, h);
        }
        // Never pow(0, 0) and never pow(negative, f): no highlight on the unlit side.
        float s = (nDotL > 0.0f && base > 0.0f) ? std::pow(base, p.shininess) : 0.0f;
        glm::vec3 specular = p.ks * light.specular * s;
        out.diffuse += factor * diffuse;
        out.specular += factor * specular;
    }
    return out;
}

glm::vec3 orientNormal(const glm::vec3& n, const glm::vec3& ng, const glm::vec3& toEye, bool twoSided) {
    if (twoSided && glm::dot(ng, toEye) < 0.0f) return -n;
    return n;
}

} // namespace core
