// The TurtleBot3 cooperative-navigation world (docs/spec/tasks.md, "TurtleBot3 cooperative
// navigation"): its immutable description, the options that vary it, and its EnvSpec,
// all available without building a DART world.
//
// Metrics per env at episode end:
//   success_rate   robots that reached their goal / 3
//   collision_rate robots that collided (with a wall or another robot) / 3
//   steps_to_goal  mean over the 3 robots of the control step (1-based) at which each
//                  reached its goal; a robot that did not reach its goal counts as 500
#pragma once

#include <array>
#include <string>

#include "sim/env.h"

namespace cimarl::sim::turtlebot3 {

inline constexpr const char* kScenarioName = "turtlebot3_nav";
inline constexpr int kRobots = 3;
inline constexpr int kBeams = 24;
inline constexpr int kObsDim = kBeams + 5;  // ranges, goal distance, sin, cos, v, w
inline constexpr int kActionDim = 5;
inline constexpr int kEpisodeLength = 500;  // control steps; an episode may end earlier

enum class Fidelity { kPlanar, kDynamic };

struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

// The world's fixed description (arena, robot, sensor, commands, rules).
struct NavParams {
  double arena_half = 2.0;  // walls at x = +-2 and y = +-2 (half-spaces)
  // TurtleBot3 Burger.
  double wheel_radius = 0.033, wheel_separation = 0.160;
  double body_radius = 0.105, body_height = 0.192;
  double mass = 1.0;
  double lidar_height = 0.18;
  double max_linear = 0.22, max_angular = 2.84;
  // Sensor.
  double range_min = 0.12, range_max = 3.5;
  // Commands: linear 0.15 m/s with one of five angular speeds, chosen by argmax.
  double command_linear = 0.15;
  std::array<double, kActionDim> command_angular = {-1.5, -0.75, 0.0, 0.75, 1.5};
  // Timing.
  double control_period = 0.2;      // the LDS-01's 5 Hz scan
  double planar_time_step = 0.04;   // 5 physics steps per control step (exact kinematics)
  double dynamic_time_step = 0.01;  // 20 physics steps per control step (see docs)
  // Rules.
  double collision_distance = 0.2;  // robot centres closer than this collide
  double goal_radius = 0.2;         // a centre closer than this to its goal reached it
  double reward_goal = 10.0, reward_collision = -10.0;
  std::array<Pose2, kRobots> starts = {Pose2{-1.2, -1.2, 0.0}, Pose2{1.2, -1.2, 1.5707963267948966},
                                       Pose2{0.0, 1.2, -1.5707963267948966}};
};

// What EnvOptions may vary; validate() before use.
struct NavOptions {
  Fidelity fidelity = Fidelity::kPlanar;
  double goal_range = 1.6;       // env.goal_range: goals uniform in [-r, r]^2
  double goal_separation = 0.6;  // env.goal_separation: from every start and other goal
};

// Reads and checks the TurtleBot3 fields of `options` (fidelity, goal range and
// separation, including that goals can be placed; no reward variant); throws std::invalid_argument
// "field env.<name> = '<value>': ..." otherwise.
NavOptions nav_options(const EnvOptions& options);

// The names `env.fidelity` accepts.
std::string fidelity_names();

// The EnvSpec of turtlebot3_nav: 3 agents, obs 29, act 5, episode_length 500 (a bound:
// episodes end earlier when no robot moves), metric names as above.
EnvSpec nav_spec();

}  // namespace cimarl::sim::turtlebot3
