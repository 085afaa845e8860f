// ROS 2 robots (ros2/, docs/ros2.md): `cimarl record` (test episodes as an MCAP file of
// ROS 2 messages). This file only parses flags.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "ros2/mcap.h"
#include "ros2/policy.h"
#include "ros2/recorder.h"

namespace cimarl::cli {
namespace {

struct RecordArgs {
  std::string checkpoint;
  ros2::RecordOptions options;
  int64_t seed = 12345;
};

void run_record(RecordArgs& a, CommandContext& ctx) {
  a.options.seed = static_cast<uint64_t>(a.seed);
  a.options.validate();
  ros2::TurtleBot3Policy policy(a.checkpoint);
  const ros2::RecordResult r = ros2::record_mcap(policy, a.options);
  // Read back with our own reader: every CRC and index checked before saying it is written.
  const ros2::McapContents contents = ros2::read_mcap(a.options.out);
  double success = 0, collision = 0;
  for (const auto& e : r.episodes) {
    success += e.success_rate;
    collision += e.collision_rate;
  }
  const double n = static_cast<double>(r.episodes.size());
  std::printf(
      "recorded %zu episodes of %s (checkpoint %s, seed %lld, no exploration) into %s: %zu "
      "messages on %zu topics in %llu chunks; success_rate %.3f, collision_rate %.3f\n",
      r.episodes.size(), policy.config().algorithm().c_str(), policy.path().c_str(),
      static_cast<long long>(a.seed), a.options.out.c_str(), contents.messages.size(),
      contents.channels.size(), static_cast<unsigned long long>(contents.chunk_count),
      success / n, collision / n);
  ctx.exit_code = 0;
}

}  // namespace

void register_ros2_commands(CLI::App& app, CommandContext& ctx) {
  auto rec = std::make_shared<RecordArgs>();
  CLI::App* record = app.add_subcommand(
      "record",
      "Test episodes of a TurtleBot3 checkpoint (exploration off, cimarl eval's first episodes "
      "of the seed) as an MCAP file of ROS 2 messages: per robot /tb3_<k>/scan, odom, cmd_vel, "
      "and /tf, /goal_markers at simulated timestamps (open in Foxglove, or ros2 bag play)");
  record
      ->add_option("checkpoint", rec->checkpoint,
                   "Checkpoint file, or a run directory (its latest checkpoint)")
      ->required();
  record->add_option("--out", rec->options.out, "The MCAP file to write (FILE.mcap)")->required();
  record->add_option("--episodes", rec->options.episodes, "Episodes to record")
      ->capture_default_str()
      ->check(in_range(1, 1000));
  record->add_option("--seed", rec->seed, "Seed of the test episodes (as cimarl eval's)")
      ->capture_default_str()
      ->check(at_least(0));
  record->callback([rec, &ctx] { run_record(*rec, ctx); });
}

}  // namespace cimarl::cli
