// Fuzzes the scene loader: the JSON text plus the files it names (OBJ, MTL, textures), given as
// "%%file NAME" parts of the input (fuzz_files.h). Bad input must end in core::Error; anything else
// (a crash, a sanitizer report, another exception, a hang, an allocation past -malloc_limit_mb) is
// a bug.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/scene.h"
#include "fuzz_files.h"

namespace {

// Tessellation and texture sizes are legal up to what memory allows (the loader checks the total
// against available memory), so a valid input may ask for gigabytes, which the fuzzer's malloc
// limit would report as a finding. Inputs asking for more than kMaxFuzzCount per parameter are
// skipped; the limit checks themselves are covered by tests/bad/.
constexpr double kMaxFuzzCount = 1024;

bool asksForTooMuch(const nlohmann::json& j) {
    if (j.is_object()) {
        for (const auto& [key, value] : j.items()) {
            bool sized = key == "segments" || key == "rings" || key == "subdivisions" || key == "resolution" ||
                         key == "squares";
            if (sized) {
                auto big = [](const nlohmann::json& v) { return v.is_number() && std::fabs(v.get<double>()) > kMaxFuzzCount; };
                if (big(value)) return true;
                if (value.is_array())
                    for (const auto& v : value)
                        if (big(v)) return true;
            }
            if (asksForTooMuch(value)) return true;
        }
    } else if (j.is_array()) {
        for (const auto& v : j)
            if (asksForTooMuch(v)) return true;
    }
    return false;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static fuzz::Scratch scratch;
    auto parts = fuzz::startInput(scratch, data, size);
    nlohmann::json parsed = nlohmann::json::parse(parts[0].data, nullptr, false, true);
    if (!parsed.is_discarded() && asksForTooMuch(parsed)) return 0;
    fuzz::writeNamedParts(scratch, parts);
    try {
        core::Scene scene = core::loadSceneFromText(parts[0].data, scratch.dir() / "scene.json", scratch.dir());
        // A loaded scene must be what the renderers can consume: every index in range.
        for (const auto& object : scene.objects) {
            const core::Mesh& m = object.mesh;
            SD_CHECK(m.normals.size() == m.positions.size() && m.uvs.size() == m.positions.size());
            SD_CHECK(m.materials.size() == m.triangles.size() && m.faceNormals.size() == m.triangles.size());
            for (const auto& t : m.triangles)
                SD_CHECK(t.x < m.positions.size() && t.y < m.positions.size() && t.z < m.positions.size());
            for (uint32_t mat : m.materials) SD_CHECK(mat < scene.materials.size());
        }
        for (const auto& material : scene.materials)
            SD_CHECK(material.texture < int(scene.textures.size()));
        SD_CHECK(scene.width >= 1 && scene.width <= core::kMaxImageSize);
        SD_CHECK(scene.height >= 1 && scene.height <= core::kMaxImageSize);
        SD_CHECK(scene.lights.size() <= core::kMaxLights);
    } catch (const core::Error&) {
        // Expected: bad input reported as a one-line error.
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz_scene: exception other than core::Error: %s\n", e.what());
        std::abort();
    }
    return 0;
}
