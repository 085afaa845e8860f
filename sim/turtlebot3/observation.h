// A TurtleBot3 robot's observation (kObsDim floats), the one NavEnv gives its policy and the
// one `cimarl drive` (ros2/) builds from a real robot's scan and odometry: one function, so
// the two cannot drift apart.
//   [0, kBeams)   lidar ranges / range_max, beam k at 2*pi*k/kBeams counter-clockwise from
//                 the heading (ranges in metres, already within range_min..range_max)
//   kBeams        distance to the goal (m)
//   kBeams + 1, 2 sin and cos of the heading error (bearing of the goal minus yaw)
//   kBeams + 3, 4 the last command: linear (m/s), angular (rad/s); 0 once the robot stopped
#pragma once

#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim::turtlebot3 {

void build_observation(const NavParams& params, const float ranges_m[kBeams], const Pose2& pose,
                       const double goal[2], double last_v, double last_w, float obs[kObsDim]);

}  // namespace cimarl::sim::turtlebot3
