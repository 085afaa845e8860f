#include "sim/turtlebot3/observation.h"

#include <cmath>

namespace cimarl::sim::turtlebot3 {

void build_observation(const NavParams& params, const float ranges_m[kBeams], const Pose2& pose,
                       const double goal[2], double last_v, double last_w, float obs[kObsDim]) {
  for (int b = 0; b < kBeams; ++b) obs[b] = static_cast<float>(ranges_m[b] / params.range_max);
  const double dx = goal[0] - pose.x, dy = goal[1] - pose.y;
  const double error = std::atan2(dy, dx) - pose.yaw;
  obs[kBeams] = static_cast<float>(std::sqrt(dx * dx + dy * dy));
  obs[kBeams + 1] = static_cast<float>(std::sin(error));
  obs[kBeams + 2] = static_cast<float>(std::cos(error));
  obs[kBeams + 3] = static_cast<float>(last_v);
  obs[kBeams + 4] = static_cast<float>(last_w);
}

}  // namespace cimarl::sim::turtlebot3
