#include "sim/particle/physics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace cimarl::sim::particle {
namespace {

// Two agents in one env at the given positions, at rest.
WorldState two_agents(double ax, double ay, double bx, double by) {
  WorldState s(1, 2, 0);
  s.agent_px = {ax, bx};
  s.agent_py = {ay, by};
  return s;
}

TEST(Physics, SoftplusIsSafeAtBothEnds) {
  EXPECT_DOUBLE_EQ(softplus(0.0), std::log(2.0));
  EXPECT_DOUBLE_EQ(softplus(1000.0), 1000.0);
  EXPECT_EQ(softplus(-1000.0), 0.0);
  EXPECT_NEAR(softplus(-30.0), std::exp(-30.0), 1e-25);
}

TEST(Physics, ActionForceIsSensitivityTimesDifferences) {
  PhysicsParams params;
  WorldState s(2, 1, 0);
  const float actions[10] = {0, 1, 0, 0, 1, 0.2f, 0.1f, 0.3f, 0.25f, 0.15f};  // [agent][env][5]
  double fx[2], fy[2];
  set_action_forces(params, s, actions, 0, 2, fx, fy);
  EXPECT_EQ(fx[0], 5.0);
  EXPECT_EQ(fy[0], -5.0);
  EXPECT_NEAR(fx[1], 5.0 * (0.1 - 0.3), 1e-6);
  EXPECT_NEAR(fy[1], 5.0 * (0.25 - 0.15), 1e-6);
}

TEST(Physics, ContactForceIsSymmetricAndPushesApart) {
  PhysicsParams params;  // agent size 0.15: contact below 0.3
  WorldState s = two_agents(0.1, 0.2, 0.1 + 0.16, 0.2 + 0.12);  // d = 0.2
  double fx[2] = {0, 0}, fy[2] = {0, 0};
  add_contact_forces(params, s, 0, 1, fx, fy);
  EXPECT_EQ(fx[0], -fx[1]);
  EXPECT_EQ(fy[0], -fy[1]);
  // Agent 0 is pushed away from agent 1, along the line of centres.
  EXPECT_LT(fx[0], 0.0);
  EXPECT_LT(fy[0], 0.0);
  EXPECT_NEAR(fx[0] * 0.12 - fy[0] * 0.16, 0.0, 1e-12);
  const double penetration = 0.001 * softplus((0.3 - 0.2) / 0.001);
  EXPECT_NEAR(std::hypot(fx[0], fy[0]), 100.0 * penetration, 1e-9);
}

TEST(Physics, NoContactForceWhenFarApart) {
  PhysicsParams params;
  WorldState s = two_agents(-0.5, 0.0, 0.5, 0.0);
  double fx[2] = {1.5, -2.0}, fy[2] = {0.25, 0.0};
  add_contact_forces(params, s, 0, 1, fx, fy);
  EXPECT_EQ(fx[0], 1.5);
  EXPECT_EQ(fx[1], -2.0);
  EXPECT_EQ(fy[0], 0.25);
  EXPECT_EQ(fy[1], 0.0);
}

TEST(Physics, DampingWithoutForce) {
  PhysicsParams params;
  WorldState s(1, 1, 0);
  s.agent_vx = {1.0};
  s.agent_vy = {-2.0};
  const double zero[1] = {0.0};
  integrate(params, s, 0, 1, zero, zero);
  EXPECT_DOUBLE_EQ(s.agent_vx[0], 0.75);
  EXPECT_DOUBLE_EQ(s.agent_vy[0], -1.5);
  EXPECT_DOUBLE_EQ(s.agent_px[0], 0.075);
  EXPECT_DOUBLE_EQ(s.agent_py[0], -0.15);
}

TEST(Physics, IntegrationOrderDampThenForceThenMove) {
  PhysicsParams params;
  WorldState s(1, 1, 0);
  s.agent_px = {0.5};
  s.agent_vx = {1.0};
  const double fx[1] = {2.0}, fy[1] = {0.0};
  integrate(params, s, 0, 1, fx, fy);
  // v = 1 * 0.75 + 2 * 0.1 = 0.95 (not (1 + 0.2) * 0.75); p moves by the new v.
  EXPECT_DOUBLE_EQ(s.agent_vx[0], 0.95);
  EXPECT_DOUBLE_EQ(s.agent_px[0], 0.5 + 0.095);
}

TEST(Physics, OnlyTheGivenEnvRangeMoves) {
  PhysicsParams params;
  WorldState s(3, 1, 0);
  s.agent_vx = {1.0, 1.0, 1.0};
  const double zero[3] = {0, 0, 0};
  integrate(params, s, 1, 2, zero, zero);
  EXPECT_EQ(s.agent_px[0], 0.0);
  EXPECT_NE(s.agent_px[1], 0.0);
  EXPECT_EQ(s.agent_px[2], 0.0);
}

}  // namespace
}  // namespace cimarl::sim::particle
