// Placeholder until the ray subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addRayCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("ray", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'ray' is not built yet"); };
    return cmd;
}

} // namespace cli
