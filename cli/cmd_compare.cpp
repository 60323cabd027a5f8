// Placeholder until the compare subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addCompareCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("compare", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'compare' is not built yet"); };
    return cmd;
}

} // namespace cli
