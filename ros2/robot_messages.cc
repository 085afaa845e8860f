#include "ros2/robot_messages.h"

#include <array>
#include <cmath>
#include <limits>

namespace cimarl::ros2 {
namespace {

constexpr double kTwoPi = 6.283185307179586;

Header header(int64_t stamp_ns, const std::string& frame) {
  Header h{};
  h.stamp = ros_time(stamp_ns);
  h.frame_id = const_cast<char*>(frame.c_str());
  return h;
}

template <class Seq, class T>
void borrow(Seq& seq, T* data, size_t n) {
  seq._buffer = data;
  seq._length = seq._maximum = static_cast<uint32_t>(n);
  seq._release = false;
}

}  // namespace

void fill_scan(ScanMessage* out, const std::string& ns, int64_t stamp_ns, const float* ranges_m,
               int beams, const tb3::NavParams& params) {
  out->frame = ns + "/base_scan";
  out->ranges.resize(static_cast<size_t>(beams));
  for (int i = 0; i < beams; ++i) {
    out->ranges[static_cast<size_t>(i)] =
        ranges_m[i] >= params.range_max ? std::numeric_limits<float>::infinity() : ranges_m[i];
  }
  LaserScan& s = out->msg;
  s = LaserScan{};
  s.header = header(stamp_ns, out->frame);
  s.angle_min = 0.0f;
  s.angle_increment = static_cast<float>(kTwoPi / beams);
  s.angle_max = static_cast<float>(kTwoPi * (beams - 1) / beams);
  s.time_increment = 0.0f;
  s.scan_time = static_cast<float>(params.control_period);
  s.range_min = static_cast<float>(params.range_min);
  s.range_max = static_cast<float>(params.range_max);
  borrow(s.ranges, out->ranges.data(), out->ranges.size());
  borrow(s.intensities, static_cast<float*>(nullptr), 0);
}

void fill_odometry(OdometryMessage* out, const std::string& ns, int64_t stamp_ns,
                   const tb3::Pose2& pose, double v, double w) {
  out->frame = kOdomFrame;
  out->child = ns + "/base_footprint";
  Odometry& o = out->msg;
  o = Odometry{};
  o.header = header(stamp_ns, out->frame);
  o.child_frame_id = const_cast<char*>(out->child.c_str());
  o.pose.pose.position.x = pose.x;
  o.pose.pose.position.y = pose.y;
  o.pose.pose.orientation = yaw_quaternion(pose.yaw);
  o.twist.twist.linear.x = v;
  o.twist.twist.angular.z = w;
}

void fill_tf(TfMessage* out, const std::vector<std::string>& namespaces, int64_t stamp_ns,
             const std::vector<tb3::Pose2>& poses) {
  const size_t n = namespaces.size();
  out->frames.resize(2 * n + 1);
  out->frames[2 * n] = kOdomFrame;
  out->transforms.assign(2 * n, TransformStamped{});
  for (size_t r = 0; r < n; ++r) {
    out->frames[2 * r] = namespaces[r] + "/base_footprint";
    out->frames[2 * r + 1] = namespaces[r] + "/base_scan";
  }
  for (size_t r = 0; r < n; ++r) {
    TransformStamped& base = out->transforms[2 * r];
    base.header = header(stamp_ns, out->frames[2 * n]);
    base.child_frame_id = const_cast<char*>(out->frames[2 * r].c_str());
    base.transform.translation.x = poses[r].x;
    base.transform.translation.y = poses[r].y;
    base.transform.rotation = yaw_quaternion(poses[r].yaw);
    TransformStamped& scan = out->transforms[2 * r + 1];
    scan.header = header(stamp_ns, out->frames[2 * r]);
    scan.child_frame_id = const_cast<char*>(out->frames[2 * r + 1].c_str());
    scan.transform.translation.z = kScanHeight;
    scan.transform.rotation.w = 1.0;
  }
  out->msg = TFMessage{};
  borrow(out->msg.transforms, out->transforms.data(), out->transforms.size());
}

void fill_goal_markers(MarkerMessage* out, const std::vector<std::string>& namespaces,
                       int64_t stamp_ns, const std::vector<std::array<double, 2>>& goals,
                       const std::vector<GoalState>& states, double goal_radius) {
  static const float kColours[3][3] = {{0.2f, 0.4f, 1.0f}, {1.0f, 0.6f, 0.1f}, {0.7f, 0.2f, 0.9f}};
  static const std::string kFrame = kOdomFrame, kNs = "goals", kEmpty;
  const size_t n = goals.size();
  out->texts.assign(n, "");
  out->markers.assign(2 * n, Marker{});
  for (size_t r = 0; r < n; ++r) {
    out->texts[r] = namespaces[r];
    for (int k = 0; k < 2; ++k) {
      Marker& m = out->markers[2 * r + static_cast<size_t>(k)];
      m.header = header(stamp_ns, kFrame);
      m.ns = const_cast<char*>(kNs.c_str());
      m.id = static_cast<int32_t>(2 * r + static_cast<size_t>(k));
      m.action = 0;  // ADD
      m.pose.position.x = goals[r][0];
      m.pose.position.y = goals[r][1];
      m.pose.orientation.w = 1.0;
      const float* c = kColours[r % 3];
      m.color.r = states[r] == GoalState::kCollided  ? 0.9f
                  : states[r] == GoalState::kReached ? 0.1f
                                                     : c[0];
      m.color.g = states[r] == GoalState::kReached    ? 0.8f
                  : states[r] == GoalState::kCollided ? 0.1f
                                                      : c[1];
      m.color.b = states[r] == GoalState::kOpen ? c[2] : 0.1f;
      m.color.a = 0.6f;
      m.text = const_cast<char*>(k == 1 ? out->texts[r].c_str() : kEmpty.c_str());
      m.texture_resource = const_cast<char*>(kEmpty.c_str());
      m.texture.header = header(stamp_ns, kEmpty);
      m.texture.format = const_cast<char*>(kEmpty.c_str());
      m.mesh_resource = const_cast<char*>(kEmpty.c_str());
      m.mesh_file.filename = const_cast<char*>(kEmpty.c_str());
      if (k == 0) {
        m.type = 3;  // CYLINDER
        m.scale.x = m.scale.y = 2 * goal_radius;
        m.scale.z = 0.02;
      } else {
        m.type = 9;  // TEXT_VIEW_FACING
        m.pose.position.z = 0.25;
        m.scale.z = 0.12;
        m.color.a = 1.0f;
      }
    }
  }
  out->msg = MarkerArray{};
  borrow(out->msg.markers, out->markers.data(), out->markers.size());
}

Twist make_twist(double v, double w) {
  Twist t{};
  t.linear.x = v;
  t.angular.z = w;
  return t;
}

}  // namespace cimarl::ros2
