#include "ros2/robot_topics.h"

#include <chrono>
#include <csignal>
#include <set>
#include <stdexcept>

namespace cimarl::ros2 {

CmdVelType parse_cmd_vel(const std::string& name) {
  if (name == "twist") return CmdVelType::kTwist;
  if (name == "stamped") return CmdVelType::kStamped;
  throw std::invalid_argument("--cmd-vel '" + name +
                              "': expected twist (ROS 2 Humble) or stamped (Jazzy)");
}

std::vector<std::string> parse_robots(const std::string& list, size_t count) {
  std::vector<std::string> out;
  size_t begin = 0;
  while (begin <= list.size()) {
    const size_t end = std::min(list.find(',', begin), list.size());
    out.push_back(list.substr(begin, end - begin));
    begin = end + 1;
  }
  for (const std::string& ns : out) check_name("--robots namespace", ns);
  if (std::set<std::string>(out.begin(), out.end()).size() != out.size()) {
    throw std::invalid_argument("--robots '" + list + "': a namespace appears twice");
  }
  if (out.size() != count) {
    throw std::invalid_argument("--robots '" + list + "': " + std::to_string(out.size()) +
                                " robots, the TurtleBot3 policy drives " + std::to_string(count));
  }
  return out;
}

CmdVelWriter::CmdVelWriter(const dds::Participant& participant, const std::string& ns,
                           CmdVelType type)
    : frame_(ns + "/base_footprint") {
  const std::string topic = topic_name(ns, "cmd_vel");
  if (type == CmdVelType::kTwist) {
    twist_ = std::make_unique<TopicWriter<Twist>>(participant, topic, QosProfile::kDefault);
  } else {
    stamped_ =
        std::make_unique<TopicWriter<TwistStamped>>(participant, topic, QosProfile::kDefault);
  }
}

void CmdVelWriter::write(double v, double w, int64_t stamp_ns) {
  if (twist_) {
    Twist t{};
    t.linear.x = v;
    t.angular.z = w;
    twist_->write(t);
    return;
  }
  TwistStamped t{};
  t.header.stamp = ros_time(stamp_ns);
  t.header.frame_id = const_cast<char*>(frame_.c_str());
  t.twist.linear.x = v;
  t.twist.angular.z = w;
  stamped_->write(t);
}

bool CmdVelWriter::wait_for_acks(std::chrono::nanoseconds timeout) const {
  return twist_ ? twist_->wait_for_acks(timeout) : stamped_->wait_for_acks(timeout);
}

uint32_t CmdVelWriter::matched_readers() const {
  return twist_ ? twist_->matched_readers() : stamped_->matched_readers();
}

CmdVelReader::CmdVelReader(const dds::Participant& participant, const std::string& ns,
                           CmdVelType type) {
  const std::string topic = topic_name(ns, "cmd_vel");
  if (type == CmdVelType::kTwist) {
    twist_ = std::make_unique<TopicReader<Twist>>(participant, topic, QosProfile::kDefault);
  } else {
    stamped_ =
        std::make_unique<TopicReader<TwistStamped>>(participant, topic, QosProfile::kDefault);
  }
}

dds_entity_t CmdVelReader::read_condition() const {
  return twist_ ? twist_->read_condition() : stamped_->read_condition();
}

bool CmdVelReader::wait_for_writers(uint32_t count, std::chrono::nanoseconds timeout) const {
  return twist_ ? twist_->wait_for_writers(count, timeout)
                : stamped_->wait_for_writers(count, timeout);
}

int64_t wall_time_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace cimarl::ros2

namespace cimarl::ros2 {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

const std::atomic<bool>& stop_on_signals() {
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

}  // namespace cimarl::ros2
