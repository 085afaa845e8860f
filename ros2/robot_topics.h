// What `cimarl drive` and `cimarl sim-robots` share: the robots' namespaces and topics, the
// cmd_vel type of the ROS 2 release (Humble: geometry_msgs/Twist, Jazzy: TwistStamped).
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/participant.h"
#include "ros2/endpoint.h"
#include "ros2/messages.h"

namespace cimarl::ros2 {

enum class CmdVelType { kTwist, kStamped };
// "twist" or "stamped"; throws std::invalid_argument naming the flag and value.
CmdVelType parse_cmd_vel(const std::string& name);

// "tb3_0,tb3_1,tb3_2" -> the namespaces, each checked (check_name); exactly `count` of them.
std::vector<std::string> parse_robots(const std::string& list, size_t count);

// A cmd_vel writer of either type.
class CmdVelWriter {
 public:
  CmdVelWriter(const dds::Participant& participant, const std::string& ns, CmdVelType type);
  void write(double v, double w, int64_t stamp_ns);
  bool wait_for_acks(std::chrono::nanoseconds timeout) const;
  uint32_t matched_readers() const;

 private:
  std::string frame_;
  std::unique_ptr<TopicWriter<Twist>> twist_;
  std::unique_ptr<TopicWriter<TwistStamped>> stamped_;
};

// A cmd_vel reader of either type: take() calls on_command(v, w) for each command.
class CmdVelReader {
 public:
  CmdVelReader(const dds::Participant& participant, const std::string& ns, CmdVelType type);
  template <class F>
  size_t take(F&& on_command) {
    if (twist_) {
      return twist_->take(
          [&](const Twist& t, const dds_sample_info_t&) { on_command(t.linear.x, t.angular.z); });
    }
    return stamped_->take([&](const TwistStamped& t, const dds_sample_info_t&) {
      on_command(t.twist.linear.x, t.twist.angular.z);
    });
  }
  dds_entity_t read_condition() const;
  bool wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const;

 private:
  std::unique_ptr<TopicReader<Twist>> twist_;
  std::unique_ptr<TopicReader<TwistStamped>> stamped_;
};

// Wall-clock time in nanoseconds (the stamps ROS 2 nodes put in headers).
int64_t wall_time_ns();

}  // namespace cimarl::ros2

namespace cimarl::ros2 {
// Sets the returned flag on SIGINT and SIGTERM (installed once per process).
const std::atomic<bool>& stop_on_signals();
}  // namespace cimarl::ros2
