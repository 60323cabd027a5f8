// Placeholder until the raster subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addRasterCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("raster", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'raster' is not built yet"); };
    return cmd;
}

} // namespace cli
