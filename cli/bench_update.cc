#include "cli/commands.h"

namespace cimarl::cli {

void register_bench_update_command(CLI::App& /*bench*/, CommandContext& /*ctx*/) {}

}  // namespace cimarl::cli
