// Placeholder until the bench subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addBenchCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("bench", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'bench' is not built yet"); };
    return cmd;
}

} // namespace cli
