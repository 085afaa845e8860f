// ROS 2 robots (ros2/, docs/ros2.md): `cimarl drive` (a trained policy on ROS 2 robots),
// `cimarl sim-robots` (the DART world as ROS 2 robots) and `cimarl record` (test episodes as
// an MCAP file of ROS 2 messages). This file only parses flags.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "cli/secure_option.h"
#include "common/config.h"
#include "ros2/driver.h"
#include "ros2/mcap.h"
#include "ros2/policy.h"
#include "ros2/recorder.h"
#include "ros2/robot_server.h"
#include "ros2/robot_topics.h"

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
      contents.channels.size(), static_cast<unsigned long long>(contents.chunk_count), success / n,
      collision / n);
  ctx.exit_code = 0;
}

// --domain, --dds-config, --secure as the other roles take them.
struct DdsArgs {
  int domain = 0;
  std::string dds_config;
  std::string secure;
  std::string role;
};

void add_dds_options(CLI::App* cmd, DdsArgs& a, const std::string& role) {
  a.role = role;
  cmd->add_option("--domain", a.domain,
                  "DDS domain id: the robots' ROS_DOMAIN_ID (0 unless they set one)")
      ->capture_default_str()
      ->check(in_range(0, 232));
  cmd->add_option("--dds-config", a.dds_config,
                  "Cyclone configuration naming the robots' network (default: loopback only)");
  add_secure_option(cmd, a.secure);
}

dds::ParticipantOptions participant_options(const DdsArgs& a) {
  dds::ParticipantOptions po;
  po.domain_id = a.domain;
  po.config_file = a.dds_config;
  po.security_dir = a.secure;
  po.security_role = a.secure.empty() ? "" : a.role;
  return po;
}

struct DriveArgs {
  std::string checkpoint;
  std::string robots = "tb3_0,tb3_1,tb3_2";
  std::string cmd_vel = "twist";
  ros2::DriveOptions options;
  DdsArgs dds;
};

void run_drive_command(DriveArgs& a, CommandContext& ctx) {
  a.options.robots = ros2::parse_robots(a.robots, 3);
  a.options.cmd_vel = ros2::parse_cmd_vel(a.cmd_vel);
  a.options.participant = participant_options(a.dds);
  a.options.validate();
  if (!a.dds.secure.empty()) check_security_dir(a.dds.secure, {a.dds.role});
  ros2::TurtleBot3Policy policy(a.checkpoint);  // a wrong scenario is refused here
  const std::atomic<bool>& stop = ros2::stop_on_signals();
  ctx.exit_code = ros2::run_drive(policy, a.options, stop, stdout);
}

struct SimRobotsArgs {
  std::string config;
  std::string robots = "tb3_0,tb3_1,tb3_2";
  std::string cmd_vel = "twist";
  std::string rate = "realtime";
  int64_t seed = 12345;
  ros2::SimRobotsOptions options;
  DdsArgs dds;
};

void run_sim_robots_command(SimRobotsArgs& a, CommandContext& ctx) {
  a.options.robots = ros2::parse_robots(a.robots, 3);
  a.options.cmd_vel = ros2::parse_cmd_vel(a.cmd_vel);
  a.options.rate = ros2::parse_rate(a.rate);
  a.options.seed = static_cast<uint64_t>(a.seed);
  a.options.participant = participant_options(a.dds);
  a.options.validate();
  if (!a.dds.secure.empty()) check_security_dir(a.dds.secure, {a.dds.role});
  const config::ExperimentConfig cfg = load_config_file(a.config);
  const std::atomic<bool>& stop = ros2::stop_on_signals();
  const ros2::SimRobotsResult r = ros2::run_sim_robots(cfg, a.options, stop, stdout);
  std::printf(
      "{\"episodes\": %d, \"success_rate\": %.6f, \"collision_rate\": %.6f, "
      "\"steps_to_goal\": %.6f, \"command_timeouts\": %llu}\n",
      r.episodes, r.success_rate, r.collision_rate, r.steps_to_goal,
      static_cast<unsigned long long>(r.command_timeouts));
  ctx.exit_code = 0;
}

}  // namespace

void register_ros2_commands(CLI::App& app, CommandContext& ctx) {
  auto drive_args = std::make_shared<DriveArgs>();
  CLI::App* drive = app.add_subcommand(
      "drive",
      "Drive ROS 2 TurtleBot3s with a trained policy: per robot, scan and odom in, the policy's "
      "command out on cmd_vel (exploration off); zero on a reached goal, a reading below "
      "--collision-range, data older than --stale-ms, and on exit (SIGINT/SIGTERM)");
  drive
      ->add_option(
          "checkpoint", drive_args->checkpoint,
          "Checkpoint file, or a run directory (its latest checkpoint); turtlebot3_nav only")
      ->required();
  drive
      ->add_option("--robots", drive_args->robots,
                   "The three robots' ROS 2 namespaces, agent k drives the k-th")
      ->capture_default_str();
  drive->add_option("--goals", drive_args->options.goals_file,
                    "File of goals, 'x y' per robot in order (metres, odom frame); default: each "
                    "robot's goal_pose topic (geometry_msgs/PoseStamped)");
  drive
      ->add_option("--cmd-vel", drive_args->cmd_vel,
                   "twist (geometry_msgs/Twist, ROS 2 Humble) or stamped (TwistStamped, Jazzy)")
      ->capture_default_str();
  drive
      ->add_option("--stale-ms", drive_args->options.stale_ms,
                   "Stop a robot whose newest scan or odometry is older than this")
      ->capture_default_str()
      ->check(in_range(1, 60000));
  drive
      ->add_option("--control-rate", drive_args->options.control_rate_hz,
                   "Commands per second (the policy was trained at 5); 0: one on each new scan "
                   "(for sim-robots --rate commands)")
      ->capture_default_str()
      ->check(in_real_range(0, 100));
  drive
      ->add_option("--collision-range", drive_args->options.collision_range,
                   "Stop a robot with a lidar reading below this many metres")
      ->capture_default_str()
      ->check(in_real_range(0, 3.4));
  drive
      ->add_option("--status-every", drive_args->options.status_every_s,
                   "Seconds between live lines (state, goal distance, command, data age); 0: none")
      ->capture_default_str()
      ->check(in_real_range(0, 3600));
  add_dds_options(drive, drive_args->dds, "drive");
  drive->callback([drive_args, &ctx] { run_drive_command(*drive_args, ctx); });

  auto sim_args = std::make_shared<SimRobotsArgs>();
  CLI::App* sim = app.add_subcommand(
      "sim-robots",
      "Serve the DART TurtleBot3 arena as three ROS 2 robots: scan, odom, tf and goal_pose out, "
      "cmd_vel in; cimarl eval's episodes of the seed; reports arrivals and collisions");
  sim->add_option("config", sim_args->config,
                  "Experiment config of turtlebot3_nav (its env settings)")
      ->required();
  sim->add_option("--robots", sim_args->robots, "The three robots' ROS 2 namespaces")
      ->capture_default_str();
  sim->add_option("--beams", sim_args->options.beams, "Lidar samples per turn")
      ->capture_default_str()
      ->check(in_range(8, 4096));
  sim->add_option("--rate", sim_args->rate,
                  "realtime (a step every 0.2 s with the newest commands) or commands (a step as "
                  "soon as every moving robot sent one)")
      ->capture_default_str();
  sim->add_option("--episodes", sim_args->options.episodes, "Episodes to serve; 0: until stopped")
      ->capture_default_str()
      ->check(in_range(0, 1000000));
  sim->add_option("--seed", sim_args->seed, "Seed of the episodes (as cimarl eval's)")
      ->capture_default_str()
      ->check(at_least(0));
  sim->add_option("--cmd-vel", sim_args->cmd_vel, "twist or stamped (as drive's)")
      ->capture_default_str();
  sim->add_option("--command-timeout", sim_args->options.command_timeout_s,
                  "With --rate commands: seconds to wait for a robot's command before zero")
      ->capture_default_str()
      ->check(in_real_range(0.01, 3600));
  add_dds_options(sim, sim_args->dds, "sim-robots");
  sim->callback([sim_args, &ctx] { run_sim_robots_command(*sim_args, ctx); });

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
