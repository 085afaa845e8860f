// VectorEnv::scene: what the particle world and the TurtleBot3 world report of a state
// placed by hand (positions, sizes, targets, lidar ray ends, events).
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/env.h"
#include "sim/particle/particle_env.h"
#include "sim/scene.h"
#include "sim/turtlebot3/nav_env.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim {
namespace {

constexpr double kPi = 3.141592653589793;

EnvOptions options(const std::string& scenario, int envs = 2) {
  EnvOptions o;
  o.scenario = scenario;
  o.num_envs = envs;
  o.seed = 5;
  return o;
}

TEST(TurtlebotScene, HandPlacedStateGivesPosesGoalsWallsAndRays) {
  using turtlebot3::NavEnv;
  using turtlebot3::Pose2;
  NavEnv env(options(turtlebot3::kScenarioName));
  // Robot 0 in the middle facing +x; the others in corners off its axes.
  const Pose2 poses[turtlebot3::kRobots] = {{0.0, 0.0, 0.0}, {1.5, -1.5, kPi}, {-1.5, 1.5, 0.5}};
  const double goals[turtlebot3::kRobots][2] = {{1.0, 1.0}, {-1.0, -1.0}, {1.2, 0.3}};
  env.set_state(1, poses, goals);
  SceneFrame f;
  ASSERT_TRUE(env.scene(1, &f));
  EXPECT_TRUE(f.walls);
  EXPECT_DOUBLE_EQ(f.x_min, -2.0);
  EXPECT_DOUBLE_EQ(f.x_max, 2.0);
  EXPECT_DOUBLE_EQ(f.y_min, -2.0);
  EXPECT_DOUBLE_EQ(f.y_max, 2.0);
  EXPECT_EQ(f.step, 0);
  ASSERT_EQ(f.agents.size(), 3u);
  ASSERT_EQ(f.targets.size(), 3u);
  for (int r = 0; r < turtlebot3::kRobots; ++r) {
    const SceneAgent& a = f.agents[static_cast<size_t>(r)];
    EXPECT_NEAR(a.position.x, poses[r].x, 1e-9) << r;
    EXPECT_NEAR(a.position.y, poses[r].y, 1e-9) << r;
    EXPECT_NEAR(std::remainder(a.yaw - poses[r].yaw, 2 * kPi), 0.0, 1e-9) << r;
    EXPECT_TRUE(a.has_heading);
    EXPECT_DOUBLE_EQ(a.radius, 0.105);
    EXPECT_EQ(a.event, SceneEvent::kNone);
    ASSERT_EQ(a.ray_ends.size(), static_cast<size_t>(turtlebot3::kBeams)) << r;
    for (const ScenePoint& end : a.ray_ends) {  // every ray ends inside the arena
      EXPECT_LE(std::abs(end.x), 2.0 + 1e-3);
      EXPECT_LE(std::abs(end.y), 2.0 + 1e-3);
    }
    const SceneTarget& g = f.targets[static_cast<size_t>(r)];
    EXPECT_EQ(g.kind, SceneTarget::Kind::kGoal);
    EXPECT_EQ(g.agent, r);
    EXPECT_DOUBLE_EQ(g.position.x, goals[r][0]);
    EXPECT_DOUBLE_EQ(g.position.y, goals[r][1]);
    EXPECT_DOUBLE_EQ(g.reach_radius, 0.2);
  }
  // Robot 0's beams along the axes (beam b at 2*pi*b/24 from its heading) end on the walls.
  const auto& rays = f.agents[0].ray_ends;
  const ScenePoint walls[4] = {{2, 0}, {0, 2}, {-2, 0}, {0, -2}};
  for (int q = 0; q < 4; ++q) {
    EXPECT_NEAR(rays[static_cast<size_t>(6 * q)].x, walls[q].x, 2e-3) << q;
    EXPECT_NEAR(rays[static_cast<size_t>(6 * q)].y, walls[q].y, 2e-3) << q;
  }
  ASSERT_TRUE(env.scene(0, &f));  // env 0 keeps its own episode, from the starts
  EXPECT_NEAR(f.agents[0].position.x, -1.2, 1e-9);
  EXPECT_NEAR(f.agents[0].position.y, -1.2, 1e-9);
}

TEST(TurtlebotScene, ReportsWhereARobotArrivedAndCollided) {
  using turtlebot3::NavEnv;
  using turtlebot3::Pose2;
  NavEnv env(options(turtlebot3::kScenarioName, 1));
  // Robot 0 just short of its goal, robot 1 against the wall, robot 2 out of the way.
  const Pose2 poses[turtlebot3::kRobots] = {{0.0, 0.0, 0.0}, {1.93, -1.0, 0.0}, {-1.5, 1.5, 0.0}};
  const double goals[turtlebot3::kRobots][2] = {{0.1, 0.0}, {-1.0, -1.0}, {1.5, 1.5}};
  env.set_state(0, poses, goals);
  std::vector<float> actions(turtlebot3::kRobots * turtlebot3::kActionDim, 0.0f);
  for (int r = 0; r < turtlebot3::kRobots; ++r) actions[r * turtlebot3::kActionDim + 2] = 1;
  env.step(actions.data());
  SceneFrame f;
  ASSERT_TRUE(env.scene(0, &f));
  EXPECT_EQ(f.step, 1);
  EXPECT_EQ(f.agents[0].event, SceneEvent::kReached);
  EXPECT_EQ(f.agents[1].event, SceneEvent::kCollided);
  EXPECT_EQ(f.agents[2].event, SceneEvent::kNone);
  EXPECT_GT(f.agents[0].position.x, 0.0);  // it moved
}

TEST(ParticleScene, AgentsAndLandmarksOrAreasAsPlaced) {
  for (const char* scenario : {"simple_spread", "sparse_spread", "sparse_domain"}) {
    auto env = make_env(options(scenario));
    auto* particles = dynamic_cast<particle::ParticleEnv*>(env.get());
    ASSERT_NE(particles, nullptr) << scenario;
    const int n = particles->world().n_agents, l = particles->world().n_landmarks;
    std::vector<double> pos(2 * n), vel(2 * n, 0.0), marks(2 * l);
    for (int i = 0; i < 2 * n; ++i) pos[i] = 0.1 * i - 0.3;
    for (int i = 0; i < 2 * l; ++i) marks[i] = 0.5 - 0.2 * i;
    particles->set_state(1, pos.data(), vel.data(), marks.data());
    SceneFrame f;
    ASSERT_TRUE(env->scene(1, &f)) << scenario;
    EXPECT_FALSE(f.walls);
    ASSERT_EQ(f.agents.size(), static_cast<size_t>(n));
    ASSERT_EQ(f.targets.size(), static_cast<size_t>(l));
    const bool areas = std::string(scenario) == "sparse_domain";
    for (int a = 0; a < n; ++a) {
      EXPECT_DOUBLE_EQ(f.agents[a].position.x, pos[2 * a]);
      EXPECT_DOUBLE_EQ(f.agents[a].position.y, pos[2 * a + 1]);
      EXPECT_DOUBLE_EQ(f.agents[a].radius, areas ? 0.1 : 0.15);
      EXPECT_FALSE(f.agents[a].has_heading);
      EXPECT_TRUE(f.agents[a].ray_ends.empty());
    }
    for (int k = 0; k < l; ++k) {
      const SceneTarget& t = f.targets[k];
      EXPECT_DOUBLE_EQ(t.position.x, marks[2 * k]);
      EXPECT_DOUBLE_EQ(t.position.y, marks[2 * k + 1]);
      EXPECT_EQ(t.kind, areas ? SceneTarget::Kind::kArea : SceneTarget::Kind::kLandmark);
      EXPECT_DOUBLE_EQ(t.radius, areas ? 0.25 : 0.05);
      if (!areas) {
        EXPECT_DOUBLE_EQ(t.reach_radius, 0.1);
      }
    }
  }
}

}  // namespace
}  // namespace cimarl::sim
