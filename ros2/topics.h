// ROS 2 topic names and QoS profiles as ROS 2 puts them on DDS.
//
// Topic /<ns>/<name> is the DDS topic "rt/<ns>/<name>" (rmw's "rt" prefix for topics).
//
// | topic (per robot namespace) | type                                | QoS (profile) |
// |-----------------------------|-------------------------------------|----------------------------|
// | scan                        | sensor_msgs/LaserScan               | sensor data: BEST_EFFORT, |
// |                             |                                     | KEEP_LAST 5, VOLATILE | |
// odom                        | nav_msgs/Odometry                   | default: RELIABLE,         |
// | cmd_vel                     | geometry_msgs/Twist (Humble) or     | KEEP_LAST 10, VOLATILE | |
// | geometry_msgs/TwistStamped (Jazzy)  |                            | | goal_pose |
// geometry_msgs/PoseStamped           | default                    | | tf | tf2_msgs/TFMessage |
// tf: RELIABLE, KEEP_LAST    | |                             | | 100, VOLATILE              | |
// goal_markers                | visualization_msgs/MarkerArray      | default                    |
// The sensor-data profile is the one a real lidar driver publishes with: a RELIABLE reader
// would not match it, so our scan reader is BEST_EFFORT (and matches a RELIABLE writer too).
// Every endpoint offers and accepts XCDR1 only (the data representation ROS 2 uses).
#pragma once

#include <memory>
#include <string>

#include <dds/dds.h>

namespace cimarl::ros2 {

enum class QosProfile { kSensorData, kDefault, kTf };

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

QosPtr make_qos(QosProfile profile);
const char* profile_name(QosProfile profile);

// Checks a ROS 2 namespace or topic name part: non-empty, [A-Za-z0-9_] and '/' separators,
// not starting with a digit or '/', no "//", no trailing '/'; throws std::invalid_argument
// "<what> '<value>': ..." otherwise.
void check_name(const std::string& what, const std::string& value);

// "rt/<ns>/<name>" ("rt/<name>" for an empty namespace); checks both parts.
std::string topic_name(const std::string& ns, const std::string& name);

}  // namespace cimarl::ros2
