// A real (or simulated ROS 2) robot's observation, built by the simulator's own code
// (sim/turtlebot3/observation.h) from what arrives over ROS 2: the resampled scan, the pose
// from odometry (x, y and the yaw of its quaternion, in the odom frame), the goal in the
// same frame and the last command sent.
#pragma once

#include "ros2/messages.h"
#include "ros2/scan.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::ros2 {

// The pose of an odometry message (position.x, position.y, yaw of the orientation).
tb3::Pose2 odometry_pose(const Odometry& odom);

// The resampling of a sensor_msgs/LaserScan (scan.h).
ResampledScan resample_scan(const LaserScan& scan, const tb3::NavParams& params);

void robot_observation(const tb3::NavParams& params, const ResampledScan& scan,
                       const tb3::Pose2& pose, const double goal[2], double last_v, double last_w,
                       float obs[tb3::kObsDim]);

}  // namespace cimarl::ros2
