// Placeholder until the info subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addInfoCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("info", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = []() -> int { core::fail("'info' is not built yet"); };
    return cmd;
}

} // namespace cli
