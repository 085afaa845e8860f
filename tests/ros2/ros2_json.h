// The C samples of idl/ros2/ as JSON, field by field in the ROS 2 definitions' names (the
// form tests/ros2/js/ros2_codec.js writes and checks). Test support: from_json allocates
// strings and sequences with Cyclone's allocator (free with dds_sample_free).
#pragma once

#include <cstring>
#include <string>
#include <type_traits>

#include <dds/dds.h>
#include <nlohmann/json.hpp>

#include "ros2/messages.h"

namespace nlohmann {
template <>
struct adl_serializer<char*> {
  static void to_json(json& j, char* const& s) { j = std::string(s ? s : ""); }
  static void from_json(const json& j, char*& s) {
    s = dds_string_dup(j.get<std::string>().c_str());
  }
};
}  // namespace nlohmann

// Cyclone's sequences (dds_sequence_*: _maximum, _length, _buffer, _release).
template <class S, std::enable_if_t<std::is_same_v<decltype(S::_release), bool>, int> = 0>
void to_json(nlohmann::json& j, const S& s) {
  j = nlohmann::json::array();
  for (uint32_t i = 0; i < s._length; ++i) j.push_back(s._buffer[i]);
}
template <class S, std::enable_if_t<std::is_same_v<decltype(S::_release), bool>, int> = 0>
void from_json(const nlohmann::json& j, S& s) {
  using E = std::remove_pointer_t<decltype(s._buffer)>;
  const uint32_t n = static_cast<uint32_t>(j.size());
  s._maximum = s._length = n;
  s._release = true;
  s._buffer = static_cast<E*>(dds_alloc(sizeof(E) * (n == 0 ? 1 : n)));
  std::memset(static_cast<void*>(s._buffer), 0, sizeof(E) * (n == 0 ? 1 : n));
  for (uint32_t i = 0; i < n; ++i) j.at(i).get_to(s._buffer[i]);
}

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(builtin_interfaces_msg_dds__Time_, sec, nanosec)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(builtin_interfaces_msg_dds__Duration_, sec, nanosec)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(std_msgs_msg_dds__Header_, stamp, frame_id)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(std_msgs_msg_dds__ColorRGBA_, r, g, b, a)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Vector3_, x, y, z)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Point_, x, y, z)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Quaternion_, x, y, z, w)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Pose_, position, orientation)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__PoseStamped_, header, pose)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__PoseWithCovariance_, pose, covariance)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Twist_, linear, angular)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__TwistStamped_, header, twist)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__TwistWithCovariance_, twist, covariance)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__Transform_, translation, rotation)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(geometry_msgs_msg_dds__TransformStamped_, header, child_frame_id,
                                   transform)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(nav_msgs_msg_dds__Odometry_, header, child_frame_id, pose, twist)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(sensor_msgs_msg_dds__LaserScan_, header, angle_min, angle_max,
                                   angle_increment, time_increment, scan_time, range_min, range_max,
                                   ranges, intensities)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(sensor_msgs_msg_dds__CompressedImage_, header, format, data)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(tf2_msgs_msg_dds__TFMessage_, transforms)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(visualization_msgs_msg_dds__UVCoordinate_, u, v)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(visualization_msgs_msg_dds__MeshFile_, filename, data)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(visualization_msgs_msg_dds__Marker_, header, ns, id, type,
                                   action, pose, scale, color, lifetime, frame_locked, points,
                                   colors, texture_resource, texture, uv_coordinates, text,
                                   mesh_resource, mesh_file, mesh_use_embedded_materials)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(visualization_msgs_msg_dds__MarkerArray_, markers)
