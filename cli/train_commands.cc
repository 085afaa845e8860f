#include "cli/commands.h"

namespace cimarl::cli {

void register_train_commands(CLI::App& /*app*/, CommandContext& /*ctx*/) {}

}  // namespace cimarl::cli
