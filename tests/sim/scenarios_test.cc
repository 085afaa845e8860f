#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/particle/scenario_registry.h"
#include "sim/particle/scenarios/simple_spread.h"

namespace cimarl::sim::particle {
namespace {

// One env of `scenario` with agents and landmarks at the given (x, y) pairs, at rest.
WorldState one_env(const Scenario& scenario, const std::vector<double>& agents,
                   const std::vector<double>& landmarks) {
  const ScenarioLayout& layout = scenario.layout();
  WorldState s(1, layout.n_agents, layout.n_landmarks);
  for (int a = 0; a < layout.n_agents; ++a) {
    s.agent_px[a] = agents[2 * a];
    s.agent_py[a] = agents[2 * a + 1];
  }
  for (int l = 0; l < layout.n_landmarks; ++l) {
    s.landmark_px[l] = landmarks[2 * l];
    s.landmark_py[l] = landmarks[2 * l + 1];
  }
  return s;
}

std::vector<double> rewards(const Scenario& scenario, const WorldState& s) {
  std::vector<double> r(static_cast<size_t>(scenario.layout().n_agents));
  scenario.reward(s, 0, 1, r.data());
  return r;
}

std::vector<double> metrics(const Scenario& scenario, const WorldState& s) {
  std::vector<double> m(2);
  scenario.metrics(s, 0, m.data());
  return m;
}

const std::vector<double> kSpreadLandmarks = {-0.5, 0.0, 0.5, 0.0, 0.0, 0.8};

TEST(SimpleSpread, AllCoveredNoCollisionsIsZero) {
  const auto scenario = make_scenario("simple_spread");
  const WorldState s = one_env(*scenario, kSpreadLandmarks, kSpreadLandmarks);
  for (double r : rewards(*scenario, s)) EXPECT_EQ(r, 0.0);
  EXPECT_EQ(metrics(*scenario, s), (std::vector<double>{3.0, 0.0}));
}

TEST(SimpleSpread, DistanceAndCollisionTermsWithAndWithoutSelf) {
  // Agents 0 and 1 collide (0.2 apart); landmarks at distance 0.1, 0.1 (nearest agent) and 0.5.
  const std::vector<double> agents = {-0.5, 0.1, -0.3, 0.1, 0.0, 0.3};
  const std::vector<double> landmarks = {-0.5, 0.0, -0.3, 0.0, 0.0, 0.8};
  const double landmark_term = -(0.1 + 0.1 + 0.5);
  const auto plain = make_scenario("simple_spread");
  const WorldState s = one_env(*plain, agents, landmarks);
  for (double r : rewards(*plain, s)) EXPECT_NEAR(r, 3 * landmark_term - 2, 1e-12);
  SimpleSpreadOptions with_self;
  with_self.count_self_collisions = true;
  const auto reference = make_simple_spread_scenario(with_self);
  for (double r : rewards(*reference, s)) EXPECT_NEAR(r, 3 * landmark_term - 2 - 3, 1e-12);
  const auto m = metrics(*plain, s);
  EXPECT_EQ(m[0], 0.0);  // 0.1 is not closer than 0.1
  EXPECT_NEAR(m[1], 0.7, 1e-12);
  EXPECT_EQ(agent_collisions(s, 0, 0, 0.15, true), 2);
  EXPECT_EQ(agent_collisions(s, 0, 0, 0.15, false), 1);
  EXPECT_EQ(agent_collisions(s, 0, 2, 0.15, false), 0);
}

TEST(SparseSpread, CoveredLandmarksAndPairsCountedOnce) {
  const auto scenario = make_scenario("sparse_spread");
  // Agent 0 on landmark 0, agent 1 0.05 from landmark 1, agent 2 0.5 from landmark 2.
  WorldState s = one_env(*scenario, {-0.5, 0.0, 0.45, 0.0, 0.0, 0.3}, kSpreadLandmarks);
  for (double r : rewards(*scenario, s)) EXPECT_EQ(r, 2.0);
  EXPECT_EQ(metrics(*scenario, s)[0], 2.0);
  EXPECT_NEAR(metrics(*scenario, s)[1], 0.05 + 0.5, 1e-12);
  // One pair 0.2 apart: -1 once, not once per agent.
  s = one_env(*scenario, {2.0, 2.0, 2.2, 2.0, -2.0, -2.0}, kSpreadLandmarks);
  for (double r : rewards(*scenario, s)) EXPECT_EQ(r, -1.0);
  // All three pairs closer than 0.3: -3; landmark 1 covered: +1.
  s = one_env(*scenario, {0.5, 0.0, 0.6, 0.0, 0.55, 0.1}, kSpreadLandmarks);
  for (double r : rewards(*scenario, s)) EXPECT_EQ(r, 1.0 - 3.0);
}

TEST(SparseDomain, OccupiedHalfOccupiedAndPairs) {
  const auto scenario = make_scenario("sparse_domain");
  const std::vector<double> areas = {-0.5, 0.0, 0.5, 0.0};
  // Agents 0, 1 inside area 0 (0.24 apart), agent 2 inside area 1, agent 3 far away.
  WorldState s = one_env(*scenario, {-0.62, 0.0, -0.38, 0.0, 0.5, 0.2, 0.0, -0.9}, areas);
  for (double r : rewards(*scenario, s)) EXPECT_NEAR(r, 1.0 + 0.1, 1e-12);
  auto m = metrics(*scenario, s);
  EXPECT_EQ(m[0], 1.0);
  EXPECT_NEAR(m[1], (0.12 + 0.12) + (0.2 + 0.88), 1e-12);
  // Both areas occupied, two agents in each; pair (0, 1) 0.1 apart: -1.
  s = one_env(*scenario, {-0.55, 0.0, -0.45, 0.0, 0.38, 0.0, 0.62, 0.0}, areas);
  for (double r : rewards(*scenario, s)) EXPECT_NEAR(r, 2.0 - 1.0, 1e-12);
  EXPECT_EQ(metrics(*scenario, s)[0], 2.0);
  // Nobody inside; pair (2, 3) 0.19 apart counted once.
  s = one_env(*scenario, {-1, 1, 1, 1, 0.0, -0.9, 0.19, -0.9}, areas);
  for (double r : rewards(*scenario, s)) EXPECT_NEAR(r, -1.0, 1e-12);
}

TEST(SparseSpread, TeamIsTheDefaultVariant) {
  const auto plain = make_scenario("sparse_spread");
  const auto team = make_scenario("sparse_spread", "team");
  const std::vector<double> agents = {-0.5, 0.05, 0.45, 0.0, 0.5, 0.1};
  EXPECT_EQ(rewards(*plain, one_env(*plain, agents, kSpreadLandmarks)),
            rewards(*team, one_env(*team, agents, kSpreadLandmarks)));
}

TEST(SparseSpread, IndividualRewardsEachAgentForItsOwnReachAndCollisions) {
  const auto scenario = make_scenario("sparse_spread", "individual");
  // Agent 0 0.09 from landmark 0 (reached), agent 1 0.11 from landmark 1 (not reached),
  // agent 2 on landmark 2; nobody within 0.3 of another.
  WorldState s = one_env(*scenario, {-0.5, 0.09, 0.61, 0.0, 0.0, 0.8}, kSpreadLandmarks);
  EXPECT_EQ(rewards(*scenario, s), (std::vector<double>{1.0, 0.0, 1.0}));
  // Metrics do not depend on the variant.
  EXPECT_EQ(metrics(*scenario, s)[0], 2.0);
  // Agents 0 and 1 both on landmark 0 and 0.05 apart: each +1 - 1; agent 2 0.27 from
  // agent 1 (0.32 from agent 0): agent 1 gets -1 more, agent 2 -1 (it reaches nothing).
  s = one_env(*scenario, {-0.5, 0.0, -0.45, 0.0, -0.18, 0.0}, kSpreadLandmarks);
  EXPECT_EQ(rewards(*scenario, s), (std::vector<double>{0.0, -1.0, -1.0}));
  // Two agents on one landmark both count (no sharing): each +1.
  s = one_env(*scenario, {-0.5, 0.0, -0.5, 0.0, 5.0, 5.0}, kSpreadLandmarks);
  const auto r = rewards(*scenario, s);
  EXPECT_EQ(r[0], 1.0 - 1.0);  // reached, and collides with agent 1
  EXPECT_EQ(r[2], 0.0);
}

TEST(SparseSpread, IndividualTouchReachesAtTheSumOfRadii) {
  const auto scenario = make_scenario("sparse_spread", "individual_touch");
  // 0.19 from landmark 0 (touching: 0.15 + 0.05 = 0.2), 0.21 from landmark 1, on landmark 2.
  WorldState s = one_env(*scenario, {-0.5, 0.19, 0.71, 0.0, 0.0, 0.8}, kSpreadLandmarks);
  EXPECT_EQ(rewards(*scenario, s), (std::vector<double>{1.0, 0.0, 1.0}));
  // The coverage metric keeps its 0.1 radius: only agent 2 covers.
  EXPECT_EQ(metrics(*scenario, s)[0], 1.0);
  EXPECT_THROW(make_scenario("sparse_spread", "touch"), std::invalid_argument);
  EXPECT_THROW(make_scenario("simple_spread", "team"), std::invalid_argument);
}

TEST(SparseDomain, IndividualRewardsOccupantsAndLoneAgents) {
  const auto scenario = make_scenario("sparse_domain", "individual");
  const std::vector<double> areas = {-0.5, 0.0, 0.5, 0.0};
  // Agents 0, 1 inside area 0 (0.24 apart), agent 2 alone in area 1, agent 3 outside.
  WorldState s = one_env(*scenario, {-0.62, 0.0, -0.38, 0.0, 0.5, 0.2, 0.0, -0.9}, areas);
  auto r = rewards(*scenario, s);
  EXPECT_NEAR(r[0], 1.0, 1e-12);
  EXPECT_NEAR(r[1], 1.0, 1e-12);
  EXPECT_NEAR(r[2], 0.1, 1e-12);
  EXPECT_NEAR(r[3], 0.0, 1e-12);
  EXPECT_EQ(metrics(*scenario, s)[0], 1.0);
  // Agents 2 and 3 0.1 apart inside area 1: occupied (+1) and colliding (-1) each;
  // agents 0 and 1 0.3 apart in area 0: occupied, not colliding.
  s = one_env(*scenario, {-0.65, 0.0, -0.35, 0.0, 0.45, 0.0, 0.55, 0.0}, areas);
  r = rewards(*scenario, s);
  EXPECT_NEAR(r[0], 1.0, 1e-12);
  EXPECT_NEAR(r[2], 0.0, 1e-12);
  // Half-occupied: exactly one agent in each area, the others outside and apart.
  s = one_env(*scenario, {-0.5, 0.0, 0.5, 0.0, 0.0, 0.9, 0.0, -0.9}, areas);
  r = rewards(*scenario, s);
  const double lone[4] = {0.1, 0.1, 0.0, 0.0};
  for (int a = 0; a < 4; ++a) EXPECT_NEAR(r[a], lone[a], 1e-12) << a;
  EXPECT_EQ(metrics(*scenario, s)[0], 0.0);
  EXPECT_THROW(make_scenario("sparse_domain", "individual_touch"), std::invalid_argument);
}

TEST(SparseDomain, ResetRedrawsAreasUntilFarApart) {
  const auto scenario = make_scenario("sparse_domain");
  WorldState s(1, 4, 2);
  Rng rng(99);
  double closest = INFINITY;
  for (int i = 0; i < 5000; ++i) {
    scenario->reset(s, 0, rng);
    const double d =
        std::hypot(s.landmark_px[0] - s.landmark_px[1], s.landmark_py[0] - s.landmark_py[1]);
    ASSERT_GE(d, 0.8);
    closest = std::min(closest, d);
    for (int k = 0; k < 2; ++k) {
      ASSERT_LE(std::fabs(s.landmark_px[k]), 0.8);
      ASSERT_LE(std::fabs(s.landmark_py[k]), 0.8);
    }
    for (int a = 0; a < 4; ++a) {
      ASSERT_LE(std::fabs(s.agent_px[a]), 1.0);
      ASSERT_EQ(s.agent_vx[a], 0.0);
      ASSERT_EQ(s.agent_vy[a], 0.0);
    }
  }
  EXPECT_LT(closest, 0.82);  // the bound is reached, so the rule is what limits it
}

TEST(Scenarios, LayoutsAsSpecified) {
  const auto spread = make_scenario("simple_spread");
  EXPECT_EQ(spread->layout().n_agents, 3);
  EXPECT_EQ(spread->layout().obs_dim, 18);
  EXPECT_EQ(spread->layout().episode_length, 25);
  EXPECT_EQ(make_scenario("sparse_spread")->layout().obs_dim, 18);
  EXPECT_EQ(make_scenario("sparse_spread")->layout().episode_length, 25);
  const auto domain = make_scenario("sparse_domain");
  EXPECT_EQ(domain->layout().n_agents, 4);
  EXPECT_EQ(domain->layout().obs_dim, 14);
  EXPECT_EQ(domain->layout().episode_length, 45);
  EXPECT_EQ(domain->layout().metric_names, (std::vector<std::string>{"coverage", "distance"}));
}

// Agent 1's observation, with values chosen so every slot is distinct.
TEST(Observations, SpreadLayout) {
  const auto scenario = make_scenario("sparse_spread");
  WorldState s =
      one_env(*scenario, {0.1, 0.2, 0.3, 0.4, 0.5, 0.75}, {1.0, 2.0, 3.0, 4.0, 5.0, 6.0});
  s.agent_vx[1] = -0.5;
  s.agent_vy[1] = 0.25;
  std::vector<float> obs(3 * 18);
  scenario->observe(s, 0, 1, obs.data());
  const std::vector<float> agent1(obs.begin() + 18, obs.begin() + 36);
  const std::vector<double> expected = {-0.5, 0.25, 0.3,  0.4, 0.7,  1.6, 2.7, 3.6, 4.7,
                                        5.6,  -0.2, -0.2, 0.2, 0.35, 0,   0,   0,   0};
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(agent1[i], expected[i], 1e-6) << i;
}

TEST(Observations, DomainLayout) {
  const auto scenario = make_scenario("sparse_domain");
  WorldState s =
      one_env(*scenario, {0.1, 0.2, 0.3, 0.4, 0.5, 0.75, -0.5, -0.25}, {1.0, 2.0, 3.0, 4.0});
  s.agent_vx[2] = 0.125;
  s.agent_vy[2] = -0.375;
  std::vector<float> obs(4 * 14);
  scenario->observe(s, 0, 1, obs.data());
  const std::vector<float> agent2(obs.begin() + 28, obs.begin() + 42);
  const std::vector<double> expected = {0.125, -0.375, 0.5,   0.75, 0.5,   1.25, 2.5,
                                        3.25,  -0.4,   -0.55, -0.2, -0.35, -1.0, -1.0};
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(agent2[i], expected[i], 1e-6) << i;
}

}  // namespace
}  // namespace cimarl::sim::particle
