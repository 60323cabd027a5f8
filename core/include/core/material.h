#pragma once
// Materials and their defaults, written once for the scene loader and the OBJ reader.
#include <optional>
#include <string>
#include <utility>

#include <glm/glm.hpp>

namespace core {

struct Material {
    std::string name;
    glm::vec3 ambient{0.8f};  // ka (default: = diffuse)
    glm::vec3 diffuse{0.8f};  // kd
    glm::vec3 specular{0};    // ks
    glm::vec3 emission{0};    // ke
    float shininess = 32;     // f >= 0
    int texture = -1;         // index into Scene::textures, -1 for none (diffuse texture T(uv))
};

// The colours and exponent a material file gave (the scene's "materials" or an MTL), each absent
// one unset.
struct MaterialKeys {
    std::optional<glm::vec3> ambient, diffuse, specular, emission;
    std::optional<float> shininess;
};

// The one place the defaults are applied: every absent key takes Material's default, and an
// absent ambient takes the diffuse colour (given or default).
inline Material makeMaterial(std::string name, const MaterialKeys& given) {
    Material m;
    m.name = std::move(name);
    if (given.diffuse) m.diffuse = *given.diffuse;
    m.ambient = given.ambient ? *given.ambient : m.diffuse;
    if (given.specular) m.specular = *given.specular;
    if (given.emission) m.emission = *given.emission;
    if (given.shininess) m.shininess = *given.shininess;
    return m;
}

// The name of the material objects get when they name none (the defaults above).
inline constexpr const char* kDefaultMaterialName = "(default)";

} // namespace core
