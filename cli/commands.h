// Subcommand registration for the `cimarl` program. Each group of subcommands lives in
// its own file and adds itself to the application here.
#pragma once

#include <CLI/CLI.hpp>

namespace cimarl::cli {

// Shared by all subcommands: a callback stores its exit status here (0 = success).
struct CommandContext {
  int exit_code = 0;
};

void register_sim_commands(CLI::App& app, CommandContext& ctx);    // sim replay, demo
void register_bench_commands(CLI::App& app, CommandContext& ctx);  // bench env, bench update
void register_train_commands(CLI::App& app, CommandContext& ctx);  // train, eval
void register_dds_commands(CLI::App& app, CommandContext& ctx);    // worker, replay, learner,
                                                                   // launch, dds-config
// experiment: the runs of a plan and their results (cli/experiment/).
void register_experiment_commands(CLI::App& app, CommandContext& ctx);
// tb-dump: the scalars of a TensorBoard event file (common/tensorboard/).
void register_tb_commands(CLI::App& app, CommandContext& ctx);
// render: test episodes of a checkpoint drawn as SVG and PNG (cli/render/).
void register_render_commands(CLI::App& app, CommandContext& ctx);
// report: one self-contained HTML page of a run directory (cli/report/).
void register_report_commands(CLI::App& app, CommandContext& ctx);
// record, drive, sim-robots: ROS 2 robots over DDS (ros2/).
void register_ros2_commands(CLI::App& app, CommandContext& ctx);

}  // namespace cimarl::cli

namespace cimarl::cli {

// `bench update` lives beside the learner code; bench_commands.cc calls this on `bench`.
void register_bench_update_command(CLI::App& bench, CommandContext& ctx);

}  // namespace cimarl::cli
