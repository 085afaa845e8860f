#include "ros2/observation.h"

#include "sim/turtlebot3/observation.h"

namespace cimarl::ros2 {

tb3::Pose2 odometry_pose(const Odometry& odom) {
  tb3::Pose2 p;
  p.x = odom.pose.pose.position.x;
  p.y = odom.pose.pose.position.y;
  p.yaw = quaternion_yaw(odom.pose.pose.orientation);
  return p;
}

ResampledScan resample_scan(const LaserScan& scan, const tb3::NavParams& params) {
  ScanView view;
  view.angle_min = scan.angle_min;
  view.angle_increment = scan.angle_increment;
  view.range_min = scan.range_min;
  view.range_max = scan.range_max;
  view.ranges = scan.ranges._buffer;
  view.count = scan.ranges._length;
  return resample_scan(view, params);
}

void robot_observation(const tb3::NavParams& params, const ResampledScan& scan,
                       const tb3::Pose2& pose, const double goal[2], double last_v, double last_w,
                       float obs[tb3::kObsDim]) {
  tb3::build_observation(params, scan.ranges, pose, goal, last_v, last_w, obs);
}

}  // namespace cimarl::ros2
