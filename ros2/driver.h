// `cimarl drive`: a trained TurtleBot3 policy on ROS 2 robots. Per robot namespace it reads
// scan (sensor-data QoS) and odom, takes its goal from a file or from goal_pose, builds the
// simulator's observation (observation.h) and publishes the policy's command on cmd_vel.
//
// Control: a robot acts on each new scan (a TurtleBot3's lidar gives 5 Hz, the policy's
// control rate), at most control_rate_hz times per second; a tick at that rate stops robots
// whose data went stale.
// Safety, checked in this order at every control step, each giving a zero command:
//   no goal yet ("no goal"); no scan or odometry yet, or the newest older than stale_ms
//   ("stale"); within the goal radius ("reached"); a resampled reading below
//   collision_range ("too close"). On exit (SIGINT/SIGTERM through `stop`) every robot is
//   sent a zero command last, and the writer waits for the robots to acknowledge it.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "ros2/policy.h"
#include "ros2/robot_topics.h"

namespace cimarl::ros2 {

struct DriveOptions {
  std::vector<std::string> robots = {"tb3_0", "tb3_1", "tb3_2"};  // agent k drives robots[k]
  std::string goals_file;  // "x y" (or "x,y") per line in the order of robots; empty: goal_pose
  CmdVelType cmd_vel = CmdVelType::kTwist;
  int stale_ms = 500;             // sensor data older than this stops the robot
  double control_rate_hz = 5.0;   // the policy's control period (0.2 s); 0: every scan, no limit
  double collision_range = 0.13;  // metres: a reading below it stops the robot
  double status_every_s = 1.0;    // live lines; 0: none
  dds::ParticipantOptions participant;

  void validate() const;  // throws std::invalid_argument naming the flag and value
};

// Reads a goals file: one "x y" or "x,y" per robot (lines after '#' ignored); throws
// std::invalid_argument "<file>:<line>: ..." otherwise.
std::vector<std::array<double, 2>> read_goals_file(const std::string& path, size_t robots);

// Runs until `stop` is set; returns the exit code (0). `out` receives the live lines.
int run_drive(TurtleBot3Policy& policy, const DriveOptions& options, const std::atomic<bool>& stop,
              std::FILE* out);

}  // namespace cimarl::ros2
