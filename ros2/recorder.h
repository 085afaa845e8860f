// `cimarl record`: test episodes of a TurtleBot3 policy (exploration off, the episodes
// `cimarl eval` runs first with the same seed) written as an MCAP file of ROS 2 messages
// (ros2msg schemas, cdr encoding) at their simulated timestamps: per robot /<ns>/scan,
// /<ns>/odom and /<ns>/cmd_vel, and /tf and /goal_markers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ros2/policy.h"

namespace cimarl::ros2 {

struct RecordOptions {
  std::string out;        // the .mcap file
  int episodes = 3;       // 1..1000
  uint64_t seed = 12345;  // eval's default: episode k is eval's episode k
  // The robots' namespaces (three).
  std::vector<std::string> robots = {"tb3_0", "tb3_1", "tb3_2"};

  void validate() const;  // throws std::invalid_argument naming the field and value
};

struct RecordedEpisode {
  int steps = 0;
  double success_rate = 0, collision_rate = 0;  // the scenario's metrics of the episode
  int64_t start_ns = 0, end_ns = 0;             // its first and last timestamps
};

struct RecordResult {
  std::vector<RecordedEpisode> episodes;
  uint64_t messages = 0;
};

// Runs the episodes and writes options.out (atomically).
RecordResult record_mcap(TurtleBot3Policy& policy, const RecordOptions& options);

// The simulated time of control step `step` of an episode starting at `start_ns`.
int64_t step_time_ns(int64_t start_ns, int step, const tb3::NavParams& params);

}  // namespace cimarl::ros2
