// Placeholder until the view subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addViewCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("view", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'view' is not built yet"); };
    return cmd;
}

} // namespace cli
