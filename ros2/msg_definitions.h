// ROS 2 message definitions (.msg text) of the types of idl/ros2/, as MCAP's "ros2msg"
// schema encoding holds them (rosbag2's form): the type's own definition, then each type it
// uses after a line of 80 '=' and "MSG: pkg/Name".
#pragma once

#include <string>

namespace cimarl::ros2 {

// The schema text of `ros_name` ("sensor_msgs/msg/LaserScan"); throws std::invalid_argument
// for a type not in idl/ros2/.
std::string ros2msg_schema(const std::string& ros_name);

}  // namespace cimarl::ros2
