// `shadediff info SCENE [--json]`: what the loader made of a scene file (docs/cli.md), as text or
// as the versioned JSON of docs/external.md. Loading is the whole check: a scene that `info`
// accepts is one both renderers accept.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/scene.h"
#include "core/texture.h"
#include "pipeline/scene_export.h"
#include "rt/embree_scene.h"

namespace cli {

namespace {

std::string vec(const glm::vec3& v) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "[%g, %g, %g]", double(v.x), double(v.y), double(v.z));
    return buf;
}

std::string materialName(const core::Scene& s, int index) {
    if (index < 0 || size_t(index) >= s.materials.size()) return "(several)";
    return s.materials[size_t(index)].name;
}

void printScene(const core::Scene& s) {
    std::printf("scene: %s\n", s.file.string().c_str());
    std::printf("image: %d x %d, background %s\n", s.width, s.height, vec(s.background).c_str());
    const core::Camera& c = s.camera;
    std::printf("camera: eye %s, target %s, up %s, fovy %g, near %g, far %g\n", vec(c.eye).c_str(),
                vec(c.target).c_str(), vec(c.up).c_str(), double(c.fovy), double(c.near), double(c.far));
    std::printf("shading: specular %s, two-sided %s\n",
                core::specularModelName(s.specularModel), s.twoSided ? "yes" : "no");

    std::printf("objects: %zu\n", s.objects.size());
    for (size_t i = 0; i < s.objects.size(); ++i) {
        const core::Object& o = s.objects[i];
        std::string shape = core::toString(o.shape) + (o.source.empty() ? "" : " (" + o.source + ")");
        std::printf("  %zu %s: %zu triangles, %zu vertices, material %s, exact: %s\n", i + 1, shape.c_str(),
                    o.mesh.triangleCount(), o.mesh.vertexCount(), materialName(s, o.material).c_str(),
                    rt::toString(rt::referenceGeometry(o)));
    }

    size_t counts[core::kLightTypeCount] = {};
    for (const core::Light& l : s.lights) counts[core::lightTypeIndex(l.type)]++;
    std::string byType;
    for (const auto& entry : core::kLightTypeNames)
        byType += (byType.empty() ? "" : ", ") + std::string(entry.name) + " " + std::to_string(counts[core::lightTypeIndex(entry.value)]);
    std::printf("lights: %zu (%s)\n", s.lights.size(), byType.c_str());
    for (size_t i = 0; i < s.lights.size(); ++i) {
        const core::Light& l = s.lights[i];
        switch (l.type) {
        case core::LightType::Ambient: std::printf("  %zu ambient: color %s\n", i + 1, vec(l.color).c_str()); break;
        case core::LightType::Point:
            std::printf("  %zu point: position %s, diffuse %s, specular %s, attenuation %s\n", i + 1,
                        vec(l.position).c_str(), vec(l.diffuse).c_str(), vec(l.specular).c_str(),
                        vec(l.attenuation).c_str());
            break;
        case core::LightType::Spot:
            std::printf("  %zu spot: position %s, direction %s, cone %g..%g deg, exponent %g, diffuse %s, "
                        "specular %s, attenuation %s\n",
                        i + 1, vec(l.position).c_str(), vec(l.direction).c_str(), double(l.innerAngle),
                        double(l.outerAngle), double(l.exponent), vec(l.diffuse).c_str(), vec(l.specular).c_str(),
                        vec(l.attenuation).c_str());
            break;
        case core::LightType::Distant:
            std::printf("  %zu distant: direction %s, diffuse %s, specular %s\n", i + 1, vec(l.direction).c_str(),
                        vec(l.diffuse).c_str(), vec(l.specular).c_str());
            break;
        }
    }

    std::printf("materials: %zu\n", s.materials.size());
    for (const core::Material& m : s.materials) {
        std::printf("  %s: ambient %s, diffuse %s, specular %s, shininess %g, emission %s", m.name.c_str(),
                    vec(m.ambient).c_str(), vec(m.diffuse).c_str(), vec(m.specular).c_str(), double(m.shininess),
                    vec(m.emission).c_str());
        // The texture's index in the list below (from 0, as in info --json), and its name.
        if (m.texture >= 0)
            std::printf(", texture %d (%s)", m.texture, s.textures[size_t(m.texture)].name.c_str());
        std::printf("\n");
    }
    std::printf("textures: %zu\n", s.textures.size());
    for (size_t i = 0; i < s.textures.size(); ++i) {
        const core::Texture& t = s.textures[i];
        // Numbered from 0, as in info --json.
        std::printf("  %zu %s: %d x %d texels, wrap %s/%s, filter min %s mag %s, max anisotropy %g, %zu levels\n", i,
                    t.name.c_str(), t.width, t.height, core::wrapName(t.wrapS), core::wrapName(t.wrapT),
                    core::filterName(t.minFilter), core::filterName(t.magFilter), double(t.maxAnisotropy),
                    1 + t.mips.size());
    }
    core::Bounds b = s.worldBounds();
    if (b.empty()) std::printf("bounds: (empty)\n");
    else std::printf("bounds: %s .. %s\n", vec(b.lo).c_str(), vec(b.hi).c_str());
    std::printf("triangles: %zu\n", s.triangleCount());
    std::printf("vertices: %zu\n", s.vertexCount());
}

} // namespace

Command addInfoCommand(CLI::App& root) {
    Command cmd;
    auto scene = std::make_shared<std::string>();
    auto json = std::make_shared<bool>(false);
    cmd.app = root.add_subcommand("info", "Load a scene and print what it holds (objects, lights, materials, "
                                          "textures, bounds, triangles)");
    cmd.app->add_option("scene", *scene, "scene file (JSON)")->required();
    cmd.app->add_flag("--json", *json, "print the fully resolved scene as JSON (schema: docs/external.md)");
    cmd.run = [scene, json]() -> int {
        core::Scene s = core::loadScene(*scene);
        if (*json) std::fputs(pipeline::sceneInfoJson(s).c_str(), stdout);
        else printScene(s);
        return 0;
    };
    return cmd;
}

} // namespace cli
