// Placeholder until the diff subcommand lands; replaced by its owner.
#include "cli/commands.h"
#include "core/error.h"

namespace cli {

Command addDiffCommand(CLI::App& root) {
    Command cmd;
    cmd.app = root.add_subcommand("diff", "(not built yet)");
    cmd.app->allow_extras();
    cmd.run = [] () -> int { core::fail("'diff' is not built yet"); };
    return cmd;
}

} // namespace cli
