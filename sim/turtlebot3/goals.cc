#include "sim/turtlebot3/goals.h"

namespace cimarl::sim::turtlebot3 {

namespace {

bool far_enough(double x, double y, double px, double py, double separation) {
  const double dx = x - px, dy = y - py;
  return dx * dx + dy * dy >= separation * separation;
}

}  // namespace

bool sample_goals(const NavParams& params, const NavOptions& options, Rng& rng, int restarts,
                  double goals[kRobots][2]) {
  const double r = options.goal_range, sep = options.goal_separation;
  for (int attempt = 0; attempt <= restarts; ++attempt) {
    int placed = 0;
    for (int tries = 0; placed < kRobots && tries < kGoalTries; ++tries) {
      const double x = rng.uniform(-r, r);
      const double y = rng.uniform(-r, r);
      bool ok = true;
      for (const Pose2& s : params.starts) ok = ok && far_enough(x, y, s.x, s.y, sep);
      for (int g = 0; g < placed; ++g) ok = ok && far_enough(x, y, goals[g][0], goals[g][1], sep);
      if (!ok) continue;
      goals[placed][0] = x;
      goals[placed][1] = y;
      ++placed;
      tries = -1;  // each goal gets its own kGoalTries draws
    }
    if (placed == kRobots) return true;
  }
  return false;
}

}  // namespace cimarl::sim::turtlebot3
