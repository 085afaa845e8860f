// Goal placement: one goal per robot uniform in [-r, r]^2, at least `separation` from
// every start and from the other goals, by rejection sampling from the env's stream.
#pragma once

#include "common/random.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim::turtlebot3 {

// Draws goals [robot][2] (x, y). Each goal gets up to kGoalTries draws; when one runs
// out the whole set is drawn again, up to `restarts` times. Returns false (goals
// unspecified) when no set was placed.
inline constexpr int kGoalTries = 100;
bool sample_goals(const NavParams& params, const NavOptions& options, Rng& rng, int restarts,
                  double goals[kRobots][2]);

}  // namespace cimarl::sim::turtlebot3
