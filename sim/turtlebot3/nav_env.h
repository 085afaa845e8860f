// A batch of TurtleBot3 arenas (turtlebot3_nav) behind the VectorEnv interface: each env
// its own DART world and random stream, the batch stepped on a ThreadPool.
//
// Per control step and robot still moving: the command at argmax of its action, then
// the events, checked on the poses after the step: collision (centres of two robots
// closer than 0.2 m, or its body touching a wall) gives -10 and freezes it; otherwise
// reaching its goal (centre within 0.2 m) gives +10 and freezes it. A collision wins
// over reaching on the same step. Both robots of a colliding pair collide, unless one
// was frozen already (it keeps its earlier outcome). An episode ends after 500 control
// steps, or earlier when no robot moves (terminal). A frozen robot's own episode is over
// (agent_done) and from its event's step on its observation shows a command of (0, 0).
// Metrics: see nav_spec.h.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "common/thread_pool.h"
#include "sim/env.h"
#include "sim/turtlebot3/nav_spec.h"
#include "sim/turtlebot3/nav_world.h"

namespace cimarl::sim::turtlebot3 {

// What became of a robot in the current episode.
enum class Outcome : uint8_t { kMoving, kReached, kCollided };

class NavEnv final : public VectorEnv {
 public:
  // Validates `options` (num_envs, threads, and nav_options) and throws
  // std::invalid_argument naming the field; options.scenario is not read.
  explicit NavEnv(const EnvOptions& options);
  ~NavEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  int num_envs() const override { return static_cast<int>(envs_.size()); }
  void reset_all() override;
  void step(const float* actions) override;
  void reset_done() override;
  const float* observations() const override { return observations_.data(); }
  const float* rewards() const override { return rewards_.data(); }
  const uint8_t* terminal() const override { return terminal_.data(); }
  const uint8_t* episode_done() const override { return episode_done_.data(); }
  const double* metrics() const override { return metrics_.data(); }
  const uint8_t* agent_done() const override { return agent_done_.data(); }
  const int32_t* episode_step() const override { return episode_step_.data(); }
  // Four words of xoshiro256** state per env.
  int rng_words_per_env() const override { return 4; }
  void get_env_rng(int env, uint64_t* out) const override;
  void set_env_rng(int env, const uint64_t* words) override;
  // Robots (pose, body radius, outcome, the last scan as ray ends), goals with their reach
  // radius, the walls.
  bool scene(int env, SceneFrame* out) const override;

  // Test API. Puts env `env` at the start of an episode with robots at `poses` and
  // goals [robot][2] (not checked against the placement rules), writes observations.
  void set_state(int env, const Pose2 poses[kRobots], const double goals[kRobots][2]);
  Pose2 pose(int env, int robot) const;
  const double* goal(int env, int robot) const;
  Outcome outcome(int env, int robot) const;
  const NavParams& params() const { return params_; }

  // ROS 2 robot API (cimarl sim-robots): one control step of env `env` with body-frame
  // commands v[r] m/s, w[r] rad/s instead of actions (clamped to the robot's limits; a
  // stopped robot stays), under the same rules as step(); and the lidar of `robot` with
  // `beams` rays in metres (NavWorld::scan_beams).
  void step_commands(int env, const double v[kRobots], const double w[kRobots]);
  void scan_beams(int env, int robot, int beams, float* ranges) const;
  const NavOptions& options() const { return nav_; }

 private:
  struct Arena;
  void reset_env(int env);
  void step_env(int env, const float* actions);
  // The step after the commands are chosen (held[r]: robot r is stopped).
  void advance_env(int env, const double v[kRobots], const double w[kRobots],
                   const uint8_t held[kRobots]);
  void observe(int env);

  NavParams params_;
  NavOptions nav_;
  EnvSpec spec_;
  std::vector<std::unique_ptr<Arena>> envs_;
  std::vector<float> observations_;
  std::vector<float> rewards_;
  std::vector<uint8_t> terminal_, episode_done_;
  std::vector<uint8_t> agent_done_;  // [robot][env]
  std::vector<double> metrics_;
  std::vector<int32_t> episode_step_;
  std::vector<int> slice_begin_;  // slice s is [slice_begin_[s], slice_begin_[s + 1])
  ThreadPool pool_;
};

}  // namespace cimarl::sim::turtlebot3
