// The TurtleBot3 navigation world: motion, lidar, events, episode ends, determinism and
// option checks, on hand-placed robots where an analytic answer exists.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/controllers.h"
#include "sim/env.h"
#include "sim/turtlebot3/nav_env.h"
#include "sim/turtlebot3/nav_spec.h"
#include "sim/turtlebot3/nav_world.h"

namespace cimarl::sim::turtlebot3 {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr int kStraight = 2;  // action index of angular 0
constexpr int kLeft = 4;      // angular +1.5 rad/s

EnvOptions options(int envs, uint64_t seed, const std::string& fidelity = "planar",
                   int threads = 1) {
  EnvOptions o;
  o.scenario = kScenarioName;
  o.num_envs = envs;
  o.seed = seed;
  o.fidelity = fidelity;
  o.threads = threads;
  return o;
}

// One-hot actions [agent][env][5]: every robot of every env takes `choice[robot]`.
std::vector<float> actions_for(int envs, const std::array<int, kRobots>& choice) {
  std::vector<float> a(static_cast<size_t>(kRobots * envs * kActionDim), 0.0f);
  for (int r = 0; r < kRobots; ++r) {
    for (int e = 0; e < envs; ++e) {
      a[(static_cast<size_t>(r) * envs + e) * kActionDim + choice[r]] = 1;
    }
  }
  return a;
}

double wrap(double angle) { return std::atan2(std::sin(angle), std::cos(angle)); }

// Far corners, facing the centre: out of each other's way and away from the walls.
const Pose2 kParked[kRobots] = {{-1.5, -1.5, 0.0}, {1.5, -1.5, kPi}, {0.0, 1.5, 0.0}};
const double kFarGoals[kRobots][2] = {{1.5, 1.5}, {-1.5, 1.5}, {0.0, -1.5}};

// Distance from (x, y) along (c, s) to the walls and the circles of the other robots;
// *graze (if given) is the smallest |miss distance - radius| over the other robots,
// *robot_hit whether the nearest hit is a robot.
double analytic_range(const NavParams& p, const Pose2 poses[kRobots], int self, double angle,
                      double* graze = nullptr, bool* robot_hit = nullptr) {
  const Pose2& me = poses[self];
  const double c = std::cos(me.yaw + angle), s = std::sin(me.yaw + angle);
  double best = std::numeric_limits<double>::infinity();
  const double a = p.arena_half;
  if (robot_hit != nullptr) *robot_hit = false;
  if (c > 1e-12) best = std::min(best, (a - me.x) / c);
  if (c < -1e-12) best = std::min(best, (-a - me.x) / c);
  if (s > 1e-12) best = std::min(best, (a - me.y) / s);
  if (s < -1e-12) best = std::min(best, (-a - me.y) / s);
  for (int o = 0; o < kRobots; ++o) {
    if (o == self) continue;
    const double dx = poses[o].x - me.x, dy = poses[o].y - me.y;
    const double along = dx * c + dy * s;
    const double miss2 = dx * dx + dy * dy - along * along;
    const double r2 = p.body_radius * p.body_radius;
    if (along > 0 && miss2 < r2 && along - std::sqrt(r2 - miss2) < best) {
      best = along - std::sqrt(r2 - miss2);
      if (robot_hit != nullptr) *robot_hit = true;
    }
    if (graze != nullptr && along > 0) {
      *graze = std::min(*graze, std::abs(std::sqrt(std::max(miss2, 0.0)) - p.body_radius));
    }
  }
  return std::clamp(best, p.range_min, p.range_max);
}

TEST(NavSpec, DescribesTheScenarioWithoutAWorld) {
  const EnvSpec spec = nav_spec();
  EXPECT_EQ(spec.scenario, "turtlebot3_nav");
  EXPECT_EQ(spec.n_agents, 3);
  EXPECT_EQ(spec.obs_dim, 29);
  EXPECT_EQ(spec.act_dim, 5);
  EXPECT_EQ(spec.episode_length, 500);
  EXPECT_EQ(spec.metric_names,
            (std::vector<std::string>{"success_rate", "collision_rate", "steps_to_goal"}));
  const auto env = make_env(options(1, 1));
  EXPECT_EQ(env->spec().metric_names, spec.metric_names);
  EXPECT_EQ(env->spec().obs_dim, spec.obs_dim);
  const auto names = scenario_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "turtlebot3_nav"), names.end());
}

TEST(PlanarMotion, StraightArcAndSpinFollowTheCommandExactly) {
  const NavParams p;
  NavWorld world(p, Fidelity::kPlanar);
  Pose2 start[kRobots] = {{0.1, -0.2, 0.3}, kParked[1], kParked[2]};
  const uint8_t moving[kRobots] = {0, 0, 0};
  // Straight at 0.15 m/s for 2 s.
  world.set_poses(start);
  for (int s = 0; s < 10; ++s) {
    const double v[kRobots] = {0.15, 0, 0}, w[kRobots] = {0, 0, 0};
    world.advance(v, w, moving);
  }
  EXPECT_NEAR(world.pose(0).x, 0.1 + 0.3 * std::cos(0.3), 1e-9);
  EXPECT_NEAR(world.pose(0).y, -0.2 + 0.3 * std::sin(0.3), 1e-9);
  EXPECT_NEAR(world.pose(0).yaw, 0.3, 1e-9);
  EXPECT_NEAR(world.pose(1).x, kParked[1].x, 1e-12);  // zero command: no motion
  // Spin in place at 1.5 rad/s for 1 s.
  world.set_poses(start);
  for (int s = 0; s < 5; ++s) {
    const double v[kRobots] = {0, 0, 0}, w[kRobots] = {1.5, 0, 0};
    world.advance(v, w, moving);
  }
  EXPECT_NEAR(world.pose(0).x, 0.1, 1e-12);
  EXPECT_NEAR(world.pose(0).y, -0.2, 1e-12);
  EXPECT_NEAR(world.pose(0).yaw, 0.3 + 1.5, 1e-9);
  // Arc: v 0.15, w 0.75 for 1.4 s, the exact circle of radius v / w.
  world.set_poses(start);
  for (int s = 0; s < 7; ++s) {
    const double v[kRobots] = {0.15, 0, 0}, w[kRobots] = {0.75, 0, 0};
    world.advance(v, w, moving);
  }
  const double radius = 0.15 / 0.75, yaw = 0.3 + 0.75 * 1.4;
  EXPECT_NEAR(world.pose(0).x, 0.1 + radius * (std::sin(yaw) - std::sin(0.3)), 1e-9);
  EXPECT_NEAR(world.pose(0).y, -0.2 - radius * (std::cos(yaw) - std::cos(0.3)), 1e-9);
  EXPECT_NEAR(world.pose(0).yaw, yaw, 1e-9);
  // Commands beyond the limits are clamped to 0.22 m/s and 2.84 rad/s.
  world.set_poses(start);
  const double v[kRobots] = {1.0, 0, 0}, w[kRobots] = {0, 9.0, 0};
  world.advance(v, w, moving);
  EXPECT_NEAR(world.pose(0).x, 0.1 + 0.22 * 0.2 * std::cos(0.3), 1e-9);
  EXPECT_NEAR(wrap(world.pose(1).yaw - kParked[1].yaw), wrap(2.84 * 0.2), 1e-9);
}

// Dynamic fidelity: wheels on a floor with friction. Tolerances: 5 mm and 0.01 rad
// after 2 s straight (0.3 m); 5 mm and 0.02 rad after a 1 s spin (1.5 rad).
TEST(DynamicMotion, StraightAndSpinFollowTheCommandWithinTolerance) {
  const NavParams p;
  NavWorld world(p, Fidelity::kDynamic);
  Pose2 start[kRobots] = {{0.1, -0.2, 0.3}, kParked[1], kParked[2]};
  const uint8_t moving[kRobots] = {0, 0, 0};
  world.set_poses(start);
  for (int s = 0; s < 10; ++s) {
    const double v[kRobots] = {0.15, 0, 0}, w[kRobots] = {0, 0, 0};
    world.advance(v, w, moving);
  }
  EXPECT_NEAR(world.pose(0).x, 0.1 + 0.3 * std::cos(0.3), 0.005);
  EXPECT_NEAR(world.pose(0).y, -0.2 + 0.3 * std::sin(0.3), 0.005);
  EXPECT_NEAR(world.pose(0).yaw, 0.3, 0.01);
  EXPECT_NEAR(world.pose(1).x, kParked[1].x, 1e-3);
  EXPECT_NEAR(world.pose(1).y, kParked[1].y, 1e-3);
  world.set_poses(start);
  for (int s = 0; s < 5; ++s) {
    const double v[kRobots] = {0, 0, 0}, w[kRobots] = {1.5, 0, 0};
    world.advance(v, w, moving);
  }
  EXPECT_NEAR(world.pose(0).x, 0.1, 0.005);
  EXPECT_NEAR(world.pose(0).y, -0.2, 0.005);
  EXPECT_NEAR(world.pose(0).yaw, 0.3 + 1.5, 0.02);
}

// Random commands for 100 s (robots kept inside by resets): upright, on the floor, finite.
TEST(DynamicMotion, StaysUprightUnderRandomCommands) {
  const NavParams p;
  NavWorld world(p, Fidelity::kDynamic);
  Rng rng(3);
  const uint8_t moving[kRobots] = {0, 0, 0};
  double worst = 0.0;
  for (int s = 0; s < 500; ++s) {
    if (s % 50 == 0) world.set_poses(p.starts.data());
    double v[kRobots], w[kRobots];
    for (int r = 0; r < kRobots; ++r) {
      v[r] = p.command_linear;
      w[r] = p.command_angular[rng.below(kActionDim)];
    }
    world.advance(v, w, moving);
    for (int r = 0; r < kRobots; ++r) {
      ASSERT_TRUE(std::isfinite(world.pose(r).x)) << "step " << s;
      worst = std::max(worst, world.tilt(r));
    }
  }
  EXPECT_LT(worst, 0.05) << "largest tilt (rad)";
}

class Lidar : public ::testing::TestWithParam<Fidelity> {};

TEST_P(Lidar, RangesMatchWallsAndRobotsAnalytically) {
  const NavParams p;
  NavWorld world(p, GetParam());
  const Pose2 layouts[][kRobots] = {
      {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, -0.6, 0.7}},     // a robot ahead, one below
      {{1.1, 0.4, 0.4}, {-1.5, -1.5, 1.0}, {1.6, 1.5, -2.0}},   // mostly walls, rotated
      {{-1.7, 1.7, -2.5}, {-1.2, 1.1, 0.0}, {-1.7, 0.3, 3.0}},  // near a corner
  };
  int checked = 0, grazing = 0;
  for (const auto& poses : layouts) {
    world.set_poses(poses);
    for (int r = 0; r < kRobots; ++r) {
      float ranges[kBeams];
      world.scan(r, ranges);
      for (int k = 0; k < kBeams; ++k) {
        double graze = 1.0;
        bool robot_hit = false;
        const double expected =
            analytic_range(p, poses, r, 2 * kPi * k / kBeams, &graze, &robot_hit);
        // A beam within 1 cm of a robot's edge may hit or miss it (Bullet's cylinder).
        if (graze < 0.01) {
          ++grazing;
          continue;
        }
        ++checked;
        // Walls (planes) are exact; Bullet's ray on a cylinder is off by up to 5 mm
        // (the LDS-01 itself is specified to +-15 mm).
        EXPECT_NEAR(ranges[k], expected, robot_hit ? 6e-3 : 1e-5) << "robot " << r << " beam " << k;
      }
    }
  }
  EXPECT_LE(grazing, 4);
  EXPECT_EQ(checked + grazing, 3 * kRobots * kBeams);
  // Robot 0 at the origin looking at robot 1 one metre ahead: its face at 0.895 m.
  world.set_poses(layouts[0]);
  float ranges[kBeams];
  world.scan(0, ranges);
  EXPECT_NEAR(ranges[0], 1.0 - p.body_radius, 1e-3);
  EXPECT_NEAR(ranges[6], 2.0, 1e-6);   // +y wall
  EXPECT_NEAR(ranges[12], 2.0, 1e-6);  // -x wall
}

TEST_P(Lidar, NoHitReadsMaxRangeAndObservationsAreScaled) {
  auto env = std::make_unique<NavEnv>(
      options(1, 1, GetParam() == Fidelity::kPlanar ? "planar" : "dynamic"));
  // Diagonal beams from the centre meet the walls at 2.83 m; axis beams at 2 m. Move to
  // (-1.9, 0) facing +x: the forward beam reaches 3.9 m > 3.5 m: no hit.
  const Pose2 poses[kRobots] = {{-1.85, 0.0, 0.0}, kParked[1], kParked[2]};
  env->set_state(0, poses, kFarGoals);
  const float* obs = env->observations();
  EXPECT_FLOAT_EQ(obs[0], 1.0f);  // 3.5 / 3.5
  EXPECT_NEAR(obs[12], 0.15 / 3.5, 1e-3);
  EXPECT_NEAR(obs[kBeams], std::hypot(1.5 + 1.85, 1.5), 1e-6);  // distance to goal
  const double error = std::atan2(1.5, 1.5 + 1.85);
  EXPECT_NEAR(obs[kBeams + 1], std::sin(error), 1e-6);
  EXPECT_NEAR(obs[kBeams + 2], std::cos(error), 1e-6);
  EXPECT_EQ(obs[kBeams + 3], 0.0f);
  EXPECT_EQ(obs[kBeams + 4], 0.0f);
}

INSTANTIATE_TEST_SUITE_P(Fidelities, Lidar,
                         ::testing::Values(Fidelity::kPlanar, Fidelity::kDynamic));

class Events : public ::testing::TestWithParam<std::string> {};

TEST_P(Events, RobotRobotCollisionWallCollisionAndGoal) {
  NavEnv env(options(3, 1, GetParam()));
  // env 0: robots 0 and 1 face each other 0.25 m apart; after one step 0.19 m: both collide.
  const Pose2 facing[kRobots] = {{0.0, 0.0, 0.0}, {0.25, 0.0, kPi}, {0.0, 1.5, kPi / 2}};
  env.set_state(0, facing, kFarGoals);
  // env 1: robot 0 drives into the +x wall (1.88 -> 1.91, body edge past 2), robot 1
  // drives along the -y wall 5 mm off it (no contact), robot 2 reaches its goal.
  const Pose2 walls[kRobots] = {{1.88, 0.0, 0.0}, {0.0, -1.89, 0.0}, {-1.0, 0.5, 0.0}};
  const double goals1[kRobots][2] = {{-1.0, -1.0}, {-1.0, 1.0}, {-0.79, 0.5}};
  env.set_state(1, walls, goals1);
  // env 2: nothing happens.
  env.set_state(2, kParked, kFarGoals);
  env.step(actions_for(3, {kStraight, kStraight, kStraight}).data());
  const float* rw = env.rewards();
  auto reward = [&](int env_index, int robot) { return rw[robot * 3 + env_index]; };
  EXPECT_EQ(reward(0, 0), -10.0f);
  EXPECT_EQ(reward(0, 1), -10.0f);
  EXPECT_EQ(reward(0, 2), 0.0f);
  EXPECT_EQ(env.outcome(0, 0), Outcome::kCollided);
  EXPECT_EQ(env.outcome(0, 1), Outcome::kCollided);
  EXPECT_EQ(env.outcome(0, 2), Outcome::kMoving);
  EXPECT_EQ(reward(1, 0), -10.0f);
  EXPECT_EQ(env.outcome(1, 0), Outcome::kCollided);
  EXPECT_EQ(reward(1, 1), 0.0f);
  EXPECT_EQ(env.outcome(1, 1), Outcome::kMoving);
  EXPECT_EQ(reward(1, 2), 10.0f);
  EXPECT_EQ(env.outcome(1, 2), Outcome::kReached);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(reward(2, r), 0.0f);
  for (int e = 0; e < 3; ++e) EXPECT_EQ(env.episode_done()[e], 0);
}

TEST_P(Events, FrozenRobotsStayPutAndTheEpisodeEndsWhenNoneMoves) {
  NavEnv env(options(2, 1, GetParam()));
  // env 0: robot 2 reaches at step 1; robots 0 and 1 collide at step 2 (0.31 -> 0.19 m).
  const Pose2 poses[kRobots] = {{0.0, 0.0, 0.0}, {0.31, 0.0, kPi}, {-1.0, 1.0, 0.0}};
  const double goals[kRobots][2] = {{1.5, 1.5}, {-1.5, 1.5}, {-0.82, 1.0}};
  env.set_state(0, poses, goals);
  env.set_state(1, kParked, kFarGoals);
  const auto straight = actions_for(2, {kStraight, kStraight, kStraight});
  env.step(straight.data());
  EXPECT_EQ(env.outcome(0, 2), Outcome::kReached);
  const Pose2 at_goal = env.pose(0, 2);
  EXPECT_EQ(env.episode_done()[0], 0);
  env.step(straight.data());
  EXPECT_EQ(env.outcome(0, 0), Outcome::kCollided);
  EXPECT_EQ(env.outcome(0, 1), Outcome::kCollided);
  EXPECT_EQ(env.rewards()[2 * 2 + 0], 0.0f);  // robot 2, env 0: no second reward
  // Nobody moves in env 0: terminal and done at step 2; env 1 goes on.
  EXPECT_EQ(env.terminal()[0], 1);
  EXPECT_EQ(env.episode_done()[0], 1);
  EXPECT_EQ(env.episode_step()[0], 2);
  EXPECT_EQ(env.episode_done()[1], 0);
  const double* m = env.metrics();
  EXPECT_DOUBLE_EQ(m[0], 1.0 / 3);                // success_rate
  EXPECT_DOUBLE_EQ(m[1], 2.0 / 3);                // collision_rate
  EXPECT_DOUBLE_EQ(m[2], (1.0 + 500 + 500) / 3);  // steps_to_goal
  const double tolerance = GetParam() == "planar" ? 0.0 : 1e-6;
  EXPECT_NEAR(env.pose(0, 2).x, at_goal.x, tolerance);
  EXPECT_NEAR(env.pose(0, 2).y, at_goal.y, tolerance);
  const float* obs = env.observations();
  EXPECT_EQ(obs[(2 * 2 + 0) * kObsDim + kBeams + 3], 0.0f);  // frozen: last command zero
  const Pose2 collided = env.pose(0, 0);
  // A finished env does not move until reset_done().
  env.step(straight.data());
  EXPECT_EQ(env.pose(0, 0).x, collided.x);
  EXPECT_EQ(env.episode_done()[0], 1);
  env.reset_done();
  EXPECT_EQ(env.episode_done()[0], 0);
  EXPECT_EQ(env.episode_step()[0], 0);
  EXPECT_NEAR(env.pose(0, 0).x, -1.2, 1e-9);  // back at the start poses
  EXPECT_EQ(env.episode_step()[1], 3);
}

TEST_P(Events, FrozenRobotsHoldWhileOthersMove) {
  NavEnv env(options(1, 1, GetParam()));
  const Pose2 poses[kRobots] = {{0.0, 0.0, 0.0}, kParked[1], kParked[2]};
  const double goals[kRobots][2] = {{0.18, 0.0}, {-1.5, 1.5}, {0.0, -1.5}};
  env.set_state(0, poses, goals);
  const auto spin = actions_for(1, {kLeft, kLeft, kLeft});
  env.step(spin.data());  // robot 0 reaches (0.03 m short of the goal's 0.2 m radius)
  ASSERT_EQ(env.outcome(0, 0), Outcome::kReached);
  const Pose2 held = env.pose(0, 0);
  for (int s = 0; s < 10; ++s) env.step(spin.data());
  const double tolerance = GetParam() == "planar" ? 0.0 : 1e-6;
  EXPECT_NEAR(env.pose(0, 0).x, held.x, tolerance);
  EXPECT_NEAR(env.pose(0, 0).y, held.y, tolerance);
  EXPECT_NEAR(env.pose(0, 0).yaw, held.yaw, tolerance);
  EXPECT_GT(std::abs(wrap(env.pose(0, 1).yaw - kParked[1].yaw)), 0.1);  // others still turn
  EXPECT_EQ(env.episode_done()[0], 0);
}

// A robot's own episode ends on its event's step: agent_done from that step on, and its
// observation shows a command of (0, 0) from that step on (the others' the command they took).
TEST_P(Events, ARobotsOwnEpisodeEndsOnItsEventsStep) {
  NavEnv env(options(1, 1, GetParam()));
  const Pose2 poses[kRobots] = {{0.0, 0.0, 0.0}, kParked[1], kParked[2]};
  const double goals[kRobots][2] = {{0.22, 0.0}, {-1.5, 1.5}, {0.0, -1.5}};
  env.set_state(0, poses, goals);
  for (int r = 0; r < kRobots; ++r) EXPECT_EQ(env.agent_done()[r], 0);
  const auto straight = actions_for(1, {kStraight, kStraight, kStraight});
  env.step(straight.data());  // robot 0: 0.03 m on, 0.19 m from its goal
  ASSERT_EQ(env.outcome(0, 0), Outcome::kReached);
  EXPECT_EQ(env.agent_done()[0], 1);
  EXPECT_EQ(env.agent_done()[1], 0);
  EXPECT_EQ(env.agent_done()[2], 0);
  const float* obs = env.observations();
  EXPECT_EQ(obs[0 * kObsDim + kBeams + 3], 0.0f);  // robot 0: stopped, no command
  EXPECT_EQ(obs[0 * kObsDim + kBeams + 4], 0.0f);
  EXPECT_NEAR(obs[1 * kObsDim + kBeams + 3], 0.15f, 1e-6);  // robot 1 still drives
  env.step(straight.data());
  EXPECT_EQ(env.agent_done()[0], 1);  // stays over until the env resets
  EXPECT_EQ(env.observations()[0 * kObsDim + kBeams + 3], 0.0f);
  const Pose2 reset_poses[kRobots] = {kParked[0], kParked[1], kParked[2]};
  env.set_state(0, reset_poses, kFarGoals);
  EXPECT_EQ(env.agent_done()[0], 0);
}

INSTANTIATE_TEST_SUITE_P(Fidelities, Events, ::testing::Values("planar", "dynamic"));

TEST(Episode, EndsAtTheTimeLimitWithoutTerminal) {
  NavEnv env(options(1, 1));
  // Circling on the spot (radius 0.1 m) never reaches or collides.
  env.set_state(0, kParked, kFarGoals);
  const auto circle = actions_for(1, {kLeft, kLeft, kLeft});
  for (int s = 0; s < 499; ++s) {
    env.step(circle.data());
    ASSERT_EQ(env.episode_done()[0], 0) << "step " << s + 1;
  }
  env.step(circle.data());
  EXPECT_EQ(env.episode_done()[0], 1);
  EXPECT_EQ(env.terminal()[0], 0);
  EXPECT_EQ(env.metrics()[0], 0.0);
  EXPECT_EQ(env.metrics()[1], 0.0);
  EXPECT_EQ(env.metrics()[2], 500.0);
  const float* obs = env.observations();
  EXPECT_FLOAT_EQ(obs[kBeams + 3], 0.15f);
  EXPECT_FLOAT_EQ(obs[kBeams + 4], 1.5f);
}

// The observation carries what the task needs: a controller that reads only the goal's
// heading error (observation entries kBeams + 1, kBeams + 2) and steers towards it, with no
// collision avoidance, reaches most goals. Catches a sign or frame error in the observation
// that would leave a learner nothing to learn from.
TEST(Episode, SteeringOnTheObservedHeadingErrorReachesMostGoals) {
  constexpr int kEnvs = 8;
  NavEnv env(options(kEnvs, 11));
  env.reset_all();
  std::vector<float> actions(static_cast<size_t>(kRobots * kEnvs * kActionDim));
  const ControllerFn heading = make_controller("heading", env.spec());
  double reached = 0, collided = 0;
  int episodes = 0;
  while (episodes < 4 * kEnvs) {
    heading(env.observations(), kEnvs, actions.data());
    env.step(actions.data());
    for (int e = 0; e < kEnvs; ++e) {
      if (!env.episode_done()[e]) continue;
      reached += env.metrics()[e * 3 + 0];
      collided += env.metrics()[e * 3 + 1];
      ++episodes;
    }
    env.reset_done();
  }
  const double success = reached / episodes, collision = collided / episodes;
  std::printf("heading controller over %d episodes: success_rate %.3f, collision_rate %.3f\n",
              episodes, success, collision);
  EXPECT_GT(success, 0.6);
  EXPECT_NEAR(success + collision, 1.0, 1e-9);  // nobody times out when steering at its goal
}

TEST(Goals, DrawnInsideTheRangeAndSeparated) {
  NavEnv env(options(4, 3));
  const NavParams& p = env.params();
  for (int round = 0; round < 100; ++round) {
    env.reset_all();
    for (int e = 0; e < 4; ++e) {
      for (int r = 0; r < kRobots; ++r) {
        const double* g = env.goal(e, r);
        EXPECT_LE(std::abs(g[0]), 1.6);
        EXPECT_LE(std::abs(g[1]), 1.6);
        for (const Pose2& s : p.starts) EXPECT_GE(std::hypot(g[0] - s.x, g[1] - s.y), 0.6);
        for (int o = 0; o < r; ++o) {
          const double* h = env.goal(e, o);
          EXPECT_GE(std::hypot(g[0] - h[0], g[1] - h[1]), 0.6);
        }
      }
    }
  }
  EXPECT_NE(env.goal(0, 0)[0], env.goal(1, 0)[0]);  // each env its own stream
}

// Observations, rewards and flags of `steps` steps under fixed random actions.
std::vector<float> rollout(VectorEnv& env, int steps) {
  const size_t batch = static_cast<size_t>(kRobots) * env.num_envs() * kActionDim;
  std::vector<float> actions(batch);
  Rng policy(99);
  const size_t n_obs = static_cast<size_t>(kRobots) * env.num_envs() * kObsDim;
  std::vector<float> trace(env.observations(), env.observations() + n_obs);
  for (int s = 0; s < steps; ++s) {
    for (float& a : actions) a = policy.uniform_float();
    env.step(actions.data());
    trace.insert(trace.end(), env.observations(), env.observations() + n_obs);
    trace.insert(trace.end(), env.rewards(), env.rewards() + kRobots * env.num_envs());
    for (int e = 0; e < env.num_envs(); ++e) {
      trace.push_back(env.episode_done()[e]);
      trace.push_back(env.terminal()[e]);
    }
    env.reset_done();
  }
  return trace;
}

bool same(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(Determinism, SameSeedSameResultUnderOneAndTwoThreads) {
  const auto a = rollout(*make_env(options(3, 7, "planar", 1)), 300);
  const auto b = rollout(*make_env(options(3, 7, "planar", 2)), 300);
  const auto c = rollout(*make_env(options(3, 8, "planar", 1)), 300);
  EXPECT_TRUE(same(a, b));
  EXPECT_FALSE(same(a, c));
  const auto d1 = rollout(*make_env(options(2, 7, "dynamic", 1)), 15);
  const auto d2 = rollout(*make_env(options(2, 7, "dynamic", 2)), 15);
  EXPECT_TRUE(same(d1, d2));
}

TEST(Determinism, RngStateRestoresTheEpisodesDrawn) {
  NavEnv env(options(2, 5));
  const auto state = env.rng_state();
  ASSERT_EQ(state.size(), 8u);
  env.reset_all();
  const double first = env.goal(1, 2)[0];
  env.reset_all();
  EXPECT_NE(env.goal(1, 2)[0], first);
  env.set_rng_state(state);
  env.reset_all();
  EXPECT_EQ(env.goal(1, 2)[0], first);
  EXPECT_THROW(env.set_rng_state({1, 2, 3}), std::invalid_argument);
}

std::string error_of(const EnvOptions& o) {
  try {
    make_env(o);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no exception";
}

TEST(Options, BadValuesAreRefusedNamingFieldAndValue) {
  EnvOptions o = options(1, 1, "kinematic");
  std::string what = error_of(o);
  EXPECT_NE(what.find("env.fidelity"), std::string::npos) << what;
  EXPECT_NE(what.find("'kinematic'"), std::string::npos) << what;
  o = options(1, 1);
  o.goal_separation = 2.5;
  what = error_of(o);
  EXPECT_NE(what.find("env.goal_separation = '2.5'"), std::string::npos) << what;
  EXPECT_NE(what.find("cannot place"), std::string::npos) << what;
  o = options(1, 1);
  o.goal_range = 0.0;
  what = error_of(o);
  EXPECT_NE(what.find("env.goal_range = '0'"), std::string::npos) << what;
  o = options(1, 1);
  o.reward_variant = "team";
  what = error_of(o);
  EXPECT_NE(what.find("env.reward_variant = 'team'"), std::string::npos) << what;
  o = options(0, 1);
  EXPECT_THROW(make_env(o), std::invalid_argument);
  o = options(1, 1, "dynamic");
  EXPECT_EQ(scenario_spec(o).obs_dim, kObsDim);  // no world built
  o.fidelity = "kinematic";
  EXPECT_THROW(scenario_spec(o), std::invalid_argument);

  config::ExperimentConfig cfg;
  cfg.set_scenario("turtlebot3_nav");
  cfg.mutable_env()->set_fidelity("dynamc");
  try {
    check_env(cfg, "run.pbtxt");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    what = e.what();
    EXPECT_EQ(what.find("run.pbtxt: field env.fidelity = 'dynamc'"), 0u) << what;
  }
  cfg.mutable_env()->set_fidelity("dynamic");
  EXPECT_NO_THROW(check_env(cfg, "run.pbtxt"));
  cfg.mutable_env()->set_goal_separation(2.5);
  EXPECT_THROW(check_env(cfg, "run.pbtxt"), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl::sim::turtlebot3
