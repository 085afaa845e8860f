#include "ros2/messages.h"

#include <cmath>
#include <stdexcept>

namespace cimarl::ros2 {
namespace {

// Splits "pkg/msg/Name"; throws unless both parts are non-empty identifiers.
void split(const std::string& ros_name, std::string* pkg, std::string* name) {
  const size_t a = ros_name.find("/msg/");
  if (a == std::string::npos || a == 0 || a + 5 >= ros_name.size() ||
      ros_name.find('/', a + 5) != std::string::npos) {
    throw std::invalid_argument("ROS 2 message name '" + ros_name + "': expected package/msg/Name");
  }
  *pkg = ros_name.substr(0, a);
  *name = ros_name.substr(a + 5);
}

}  // namespace

std::string dds_type_name(const std::string& ros_name) {
  std::string pkg, name;
  split(ros_name, &pkg, &name);
  return pkg + "::msg::dds_::" + name + "_";
}

std::string short_type_name(const std::string& ros_name) {
  std::string pkg, name;
  split(ros_name, &pkg, &name);
  return pkg + "/" + name;
}

Time ros_time(int64_t ns) {
  Time t;
  t.sec = static_cast<int32_t>(ns / 1000000000);
  t.nanosec = static_cast<uint32_t>(ns % 1000000000);
  return t;
}

Quaternion yaw_quaternion(double yaw) {
  Quaternion q;
  q.x = 0.0;
  q.y = 0.0;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

double quaternion_yaw(const Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

}  // namespace cimarl::ros2
