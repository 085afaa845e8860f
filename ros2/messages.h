// The ROS 2 messages of idl/ros2/ros2.idl on the C++ side: for each C type its ROS 2 name
// ("geometry_msgs/msg/Twist") and Cyclone topic descriptor, whose type name is the one
// rmw_cyclonedds_cpp registers ("geometry_msgs::msg::dds_::Twist_").
#pragma once

#include <string>

#include <dds/dds.h>

#include "idl/ros2/ros2.h"

namespace cimarl::ros2 {

// C type -> ROS 2 name and descriptor.
template <class T>
struct MessageTraits;

#define CIMARL_ROS2_MESSAGE(pkg, name)                                                           \
  template <>                                                                                    \
  struct MessageTraits<pkg##_msg_dds__##name##_> {                                               \
    static constexpr const char* kRosName = #pkg "/msg/" #name;                                  \
    static const dds_topic_descriptor_t* descriptor() { return &pkg##_msg_dds__##name##__desc; } \
  };

CIMARL_ROS2_MESSAGE(builtin_interfaces, Time)
CIMARL_ROS2_MESSAGE(builtin_interfaces, Duration)
CIMARL_ROS2_MESSAGE(std_msgs, Header)
CIMARL_ROS2_MESSAGE(std_msgs, ColorRGBA)
CIMARL_ROS2_MESSAGE(geometry_msgs, Vector3)
CIMARL_ROS2_MESSAGE(geometry_msgs, Point)
CIMARL_ROS2_MESSAGE(geometry_msgs, Quaternion)
CIMARL_ROS2_MESSAGE(geometry_msgs, Pose)
CIMARL_ROS2_MESSAGE(geometry_msgs, PoseStamped)
CIMARL_ROS2_MESSAGE(geometry_msgs, PoseWithCovariance)
CIMARL_ROS2_MESSAGE(geometry_msgs, Twist)
CIMARL_ROS2_MESSAGE(geometry_msgs, TwistStamped)
CIMARL_ROS2_MESSAGE(geometry_msgs, TwistWithCovariance)
CIMARL_ROS2_MESSAGE(geometry_msgs, Transform)
CIMARL_ROS2_MESSAGE(geometry_msgs, TransformStamped)
CIMARL_ROS2_MESSAGE(nav_msgs, Odometry)
CIMARL_ROS2_MESSAGE(sensor_msgs, LaserScan)
CIMARL_ROS2_MESSAGE(sensor_msgs, CompressedImage)
CIMARL_ROS2_MESSAGE(tf2_msgs, TFMessage)
CIMARL_ROS2_MESSAGE(visualization_msgs, UVCoordinate)
CIMARL_ROS2_MESSAGE(visualization_msgs, MeshFile)
CIMARL_ROS2_MESSAGE(visualization_msgs, Marker)
CIMARL_ROS2_MESSAGE(visualization_msgs, MarkerArray)

#undef CIMARL_ROS2_MESSAGE

// "pkg/msg/Name" -> "pkg::msg::dds_::Name_", the DDS type name ROS 2 matches on; throws
// std::invalid_argument unless the name has that form.
std::string dds_type_name(const std::string& ros_name);

// "pkg/msg/Name" -> "pkg/Name", the short form MCAP's ros2msg schemas and Foxglove use.
std::string short_type_name(const std::string& ros_name);

// Shorthands.
using Time = builtin_interfaces_msg_dds__Time_;
using Header = std_msgs_msg_dds__Header_;
using Twist = geometry_msgs_msg_dds__Twist_;
using TwistStamped = geometry_msgs_msg_dds__TwistStamped_;
using PoseStamped = geometry_msgs_msg_dds__PoseStamped_;
using Quaternion = geometry_msgs_msg_dds__Quaternion_;
using Odometry = nav_msgs_msg_dds__Odometry_;
using LaserScan = sensor_msgs_msg_dds__LaserScan_;
using TFMessage = tf2_msgs_msg_dds__TFMessage_;
using TransformStamped = geometry_msgs_msg_dds__TransformStamped_;
using Marker = visualization_msgs_msg_dds__Marker_;
using MarkerArray = visualization_msgs_msg_dds__MarkerArray_;

// builtin_interfaces/Time of `ns` nanoseconds (>= 0).
Time ros_time(int64_t ns);
// The yaw-only quaternion (rotation about z).
Quaternion yaw_quaternion(double yaw);
// The yaw of a quaternion (rotation about z of its z-y-x Euler angles).
double quaternion_yaw(const Quaternion& q);

}  // namespace cimarl::ros2
