// A trained TurtleBot3 policy from a checkpoint (or a run's latest), acting as the evaluation
// protocol does (exploration off) on the three robots' observations, for `cimarl drive` and
// `cimarl record`. A checkpoint of another scenario is refused.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/proto/config.pb.h"
#include "common/random.h"
#include "nn/policy.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::ros2 {

namespace tb3 = sim::turtlebot3;

class TurtleBot3Policy {
 public:
  // Reads `checkpoint_or_run` (learner/checkpoint.h: a file or a run directory). Throws
  // std::invalid_argument "<file>: scenario '<name>' ..." unless its scenario is
  // turtlebot3_nav, and CheckpointError for a damaged file.
  explicit TurtleBot3Policy(const std::string& checkpoint_or_run);

  // obs: [robot][kObsDim]; writes each robot's command index (argmax of its action).
  void act(const float obs[tb3::kRobots * tb3::kObsDim], int command[tb3::kRobots]);

  const config::ExperimentConfig& config() const { return cfg_; }
  const std::string& path() const { return path_; }  // the checkpoint file used
  int64_t episodes() const { return episodes_; }     // training episodes of the checkpoint
  const nn::Params& block() const { return policy_.block(); }

 private:
  config::ExperimentConfig cfg_;
  std::string path_;
  int64_t episodes_ = 0;
  PolicySet policy_;
  Rng rng_;
  std::array<float, tb3::kRobots * tb3::kActionDim> actions_{};
};

// The body-frame command of command index `command` (NavEnv's mapping: command_linear and
// command_angular[command], clamped to the robot's limits).
void command_velocity(const tb3::NavParams& params, int command, double* v, double* w);

}  // namespace cimarl::ros2
