// Fuzzes the OBJ/MTL path: the main part of the input is the OBJ file, "%%file NAME" parts are
// the MTL and texture files it names (fuzz_files.h). The input's size picks the normal mode so all
// three are exercised.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>

#include "core/error.h"
#include "core/obj.h"
#include "core/scene.h"
#include "fuzz_files.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    static fuzz::Scratch scratch;
    auto parts = fuzz::startInput(scratch, data, size);
    fuzz::writeNamedParts(scratch, parts);
    if (!scratch.write("model.obj", parts[0].data)) return 0;
    core::Scene scene;
    core::ObjLoadOptions options;
    options.normals = core::NormalMode(size % 3);
    try {
        core::Mesh mesh = core::mergeObj(scene, core::loadObj(scratch.dir() / "model.obj", options), std::nullopt);
        SD_CHECK(!mesh.triangles.empty());
        SD_CHECK(mesh.normals.size() == mesh.positions.size() && mesh.uvs.size() == mesh.positions.size());
        SD_CHECK(mesh.materials.size() == mesh.triangles.size());
        for (const auto& t : mesh.triangles)
            SD_CHECK(t.x < mesh.positions.size() && t.y < mesh.positions.size() && t.z < mesh.positions.size());
        for (uint32_t m : mesh.materials) SD_CHECK(m < scene.materials.size());
        for (const auto& p : mesh.positions) SD_CHECK(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
    } catch (const core::Error&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz_obj: exception other than core::Error: %s\n", e.what());
        std::abort();
    }
    return 0;
}
