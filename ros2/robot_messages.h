// The ROS 2 messages of a simulated TurtleBot3, as the real robot's nodes send them: the
// lidar's scan (ranges in metres, inf where nothing is within range), odometry in the odom
// frame, the odom -> base_footprint -> base_scan transforms, commands, and goal markers.
// Frames are "<ns>/base_footprint" and "<ns>/base_scan" below one shared "odom" frame (the
// arena's: every robot's odometry starts from the arena's origin, so goals are in it too).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ros2/messages.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::ros2 {

namespace tb3 = sim::turtlebot3;

inline constexpr const char* kOdomFrame = "odom";
inline constexpr double kScanHeight = 0.18;  // base_footprint -> base_scan (NavParams)

// A LaserScan whose strings and ranges point into this object (keep it alive while the
// message is used).
struct ScanMessage {
  LaserScan msg{};
  std::vector<float> ranges;
  std::string frame;
};
// `beams` readings over a full turn counter-clockwise from the heading; range_max (or more)
// becomes +inf as on a TurtleBot3's lidar. `ranges_m` has `beams` values in metres.
void fill_scan(ScanMessage* out, const std::string& ns, int64_t stamp_ns, const float* ranges_m,
               int beams, const tb3::NavParams& params);

struct OdometryMessage {
  Odometry msg{};
  std::string frame, child;
};
void fill_odometry(OdometryMessage* out, const std::string& ns, int64_t stamp_ns,
                   const tb3::Pose2& pose, double v, double w);

struct TfMessage {
  TFMessage msg{};
  std::vector<TransformStamped> transforms;
  std::vector<std::string> frames;  // child frames, two per robot
};
// odom -> <ns>/base_footprint at each pose and <ns>/base_footprint -> <ns>/base_scan.
void fill_tf(TfMessage* out, const std::vector<std::string>& namespaces, int64_t stamp_ns,
             const std::vector<tb3::Pose2>& poses);

enum class GoalState { kOpen, kReached, kCollided };
struct MarkerMessage {
  MarkerArray msg{};
  std::vector<Marker> markers;
  std::vector<std::string> texts;
};
// One cylinder per goal (reach radius, robot's colour; green reached, red collided) and its
// robot's name above it.
void fill_goal_markers(MarkerMessage* out, const std::vector<std::string>& namespaces,
                       int64_t stamp_ns, const std::vector<std::array<double, 2>>& goals,
                       const std::vector<GoalState>& states, double goal_radius);

// geometry_msgs/Twist of a command.
Twist make_twist(double v, double w);

}  // namespace cimarl::ros2
