// `cimarl sim-robots`: the DART world served as ROS 2 TurtleBot3s. Per robot namespace it
// publishes scan (a TurtleBot3 lidar: `beams` samples over a full turn, metres, inf beyond
// range; sensor-data QoS), odom and the odom -> base_footprint -> base_scan transforms on
// tf, and the episode's goal on goal_pose (and /goal_markers); it applies cmd_vel.
//
// Episodes are those `cimarl eval` runs first with the seed (episode k: evaluation stream k),
// under the simulator's rules (NavEnv: collisions and arrivals freeze a robot, 500 steps).
// Rate: `realtime` steps every control period (0.2 s) with each robot's newest command (zero
// if none came within the last second); `commands` steps as soon as every moving robot sent a
// command after the state was published (a robot silent for command_timeout_s gets zero).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "common/proto/config.pb.h"
#include "ros2/robot_topics.h"

namespace cimarl::ros2 {

struct SimRobotsOptions {
  std::vector<std::string> robots = {"tb3_0", "tb3_1", "tb3_2"};
  int beams = 360;  // lidar samples per turn (the LDS-01's 360; 230 as a real one may give)
  enum class Rate { kRealtime, kCommands } rate = Rate::kRealtime;
  int episodes = 0;       // 0: until stopped
  uint64_t seed = 12345;  // eval's default
  CmdVelType cmd_vel = CmdVelType::kTwist;
  double command_timeout_s = 10;  // commands rate: the longest wait for a robot's command
  int settle_ms = 300;            // after a new episode's goals, before its first scan
  dds::ParticipantOptions participant;

  void validate() const;  // throws std::invalid_argument naming the flag and value
};

// "realtime" or "commands".
SimRobotsOptions::Rate parse_rate(const std::string& name);

struct SimRobotsResult {
  int episodes = 0;
  double success_rate = 0, collision_rate = 0, steps_to_goal = 0;  // means over episodes
  uint64_t command_timeouts = 0;  // commands rate: robots stepped with zero after a timeout
};

// Runs until `stop` or options.episodes; reports arrivals, collisions and each episode on
// `out`, and returns the means.
SimRobotsResult run_sim_robots(const config::ExperimentConfig& cfg, const SimRobotsOptions& options,
                               const std::atomic<bool>& stop, std::FILE* out);

}  // namespace cimarl::ros2
