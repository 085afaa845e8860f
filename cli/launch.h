// `cimarl launch`: replay, learner and K workers as child processes on this host.
#pragma once

#include <CLI/CLI.hpp>

#include "cli/commands.h"

namespace cimarl::cli {

void register_launch_command(CLI::App& app, CommandContext& ctx);

}  // namespace cimarl::cli
