// `shadediff export SCENE -o FILE`: the triangles both renderers draw, as OBJ + MTL or glTF 2.0
// (docs/external.md).
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/scene.h"
#include "pipeline/scene_export.h"

namespace cli {

Command addExportCommand(CLI::App& root) {
    Command cmd;
    auto scene = std::make_shared<std::string>();
    auto out = std::make_shared<std::string>();
    cmd.app = root.add_subcommand("export", "Write the scene's world-space triangles, materials, camera and lights "
                                            "as OBJ + MTL (.obj) or glTF 2.0 (.gltf, .glb)");
    cmd.app->add_option("scene", *scene, "scene file (JSON)")->required();
    cmd.app->add_option("-o,--output", *out, "output file: .obj (with .mtl beside it), .gltf or .glb")->required();
    cmd.run = [scene, out]() -> int {
        core::Scene s = core::loadScene(*scene);
        pipeline::exportScene(s, *out);
        return 0;
    };
    return cmd;
}

} // namespace cli
