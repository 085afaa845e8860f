#include "ros2/recorder.h"

#include <array>
#include <cmath>
#include <stdexcept>

#include "common/build_info.h"
#include "learner/evaluate.h"
#include "ros2/cdr.h"
#include "ros2/mcap.h"
#include "ros2/msg_definitions.h"
#include "ros2/robot_messages.h"
#include "ros2/topics.h"
#include "sim/env.h"
#include "sim/turtlebot3/nav_env.h"

namespace cimarl::ros2 {
namespace {

constexpr int64_t kFirstStampNs = 1000000000;  // 1 s: ROS time 0 reads as "unset"
constexpr int64_t kEpisodeGapNs = 1000000000;

class Channels {
 public:
  explicit Channels(McapWriter* writer) : writer_(writer) {}
  uint16_t add(const std::string& topic, const std::string& ros_type) {
    auto it = schema_.find(ros_type);
    if (it == schema_.end()) {
      it =
          schema_
              .emplace(ros_type, writer_->add_schema(ros_type, "ros2msg", ros2msg_schema(ros_type)))
              .first;
    }
    return writer_->add_channel(it->second, topic, "cdr");
  }
  template <class T>
  void write(uint16_t channel, int64_t stamp_ns, const T& msg) {
    const std::vector<uint8_t> bytes = serialize(msg);
    writer_->write_message(channel, static_cast<uint64_t>(stamp_ns),
                           static_cast<uint64_t>(stamp_ns), bytes.data(), bytes.size());
  }

 private:
  McapWriter* writer_;
  std::map<std::string, uint16_t> schema_;
};

GoalState goal_state(tb3::Outcome o) {
  return o == tb3::Outcome::kReached    ? GoalState::kReached
         : o == tb3::Outcome::kCollided ? GoalState::kCollided
                                        : GoalState::kOpen;
}

}  // namespace

void RecordOptions::validate() const {
  if (out.empty()) throw std::invalid_argument("--out FILE.mcap is required");
  if (episodes < 1 || episodes > 1000) {
    throw std::invalid_argument("--episodes must be in 1..1000, got " + std::to_string(episodes));
  }
  if (robots.size() != static_cast<size_t>(tb3::kRobots)) {
    throw std::invalid_argument("robots: " + std::to_string(robots.size()) +
                                " namespaces, the policy drives " + std::to_string(tb3::kRobots));
  }
  for (const std::string& ns : robots) check_name("robot namespace", ns);
}

int64_t step_time_ns(int64_t start_ns, int step, const tb3::NavParams& params) {
  return start_ns + static_cast<int64_t>(std::llround(step * params.control_period * 1e9));
}

RecordResult record_mcap(TurtleBot3Policy& policy, const RecordOptions& options) {
  options.validate();
  McapWriter writer(options.out, "ros2", std::string("cimarl ") + build_describe());
  Channels channels(&writer);
  const int n = tb3::kRobots;
  std::vector<uint16_t> scan_ch(n), odom_ch(n), cmd_ch(n);
  for (int r = 0; r < n; ++r) {
    const std::string& ns = options.robots[static_cast<size_t>(r)];
    scan_ch[r] = channels.add("/" + ns + "/scan", "sensor_msgs/msg/LaserScan");
    odom_ch[r] = channels.add("/" + ns + "/odom", "nav_msgs/msg/Odometry");
    cmd_ch[r] = channels.add("/" + ns + "/cmd_vel", "geometry_msgs/msg/Twist");
  }
  const uint16_t tf_ch = channels.add("/tf", "tf2_msgs/msg/TFMessage");
  const uint16_t marker_ch = channels.add("/goal_markers", "visualization_msgs/msg/MarkerArray");

  RecordResult result;
  int64_t start = kFirstStampNs;
  ScanMessage scan;
  OdometryMessage odom;
  TfMessage tf;
  MarkerMessage markers;
  for (int e = 0; e < options.episodes; ++e) {
    sim::EnvOptions eo = sim::env_options(policy.config());
    eo.num_envs = 1;
    eo.threads = 1;
    eo.seed = options.seed;
    eo.stream_base = kEvalStreamBase + static_cast<uint64_t>(e);
    tb3::NavEnv env(eo);
    env.reset_all();  // as evaluation's rollout does: its episodes are the stream's second draw
    const tb3::NavParams& params = env.params();
    std::vector<std::array<double, 2>> goals(n);
    for (int r = 0; r < n; ++r) goals[r] = {env.goal(0, r)[0], env.goal(0, r)[1]};
    std::vector<GoalState> states(n, GoalState::kOpen);
    std::array<double, tb3::kRobots> v{}, w{};
    RecordedEpisode ep;
    ep.start_ns = start;
    int64_t t = start;
    std::array<float, tb3::kRobots * tb3::kActionDim> actions{};
    for (int step = 0;; ++step) {
      t = step_time_ns(start, step, params);
      // The state after the last command: scans, odometry, transforms, markers on change.
      const float* obs = env.observations();
      std::vector<tb3::Pose2> poses(n);
      bool changed = step == 0;
      for (int r = 0; r < n; ++r) {
        poses[r] = env.pose(0, r);
        float ranges[tb3::kBeams];
        for (int b = 0; b < tb3::kBeams; ++b) {
          ranges[b] = static_cast<float>(obs[r * tb3::kObsDim + b] * params.range_max);
        }
        fill_scan(&scan, options.robots[r], t, ranges, tb3::kBeams, params);
        channels.write(scan_ch[r], t, scan.msg);
        fill_odometry(&odom, options.robots[r], t, poses[r], v[r], w[r]);
        channels.write(odom_ch[r], t, odom.msg);
        const GoalState s = goal_state(env.outcome(0, r));
        changed = changed || s != states[r];
        states[r] = s;
      }
      fill_tf(&tf, options.robots, t, poses);
      channels.write(tf_ch, t, tf.msg);
      if (changed) {
        fill_goal_markers(&markers, options.robots, t, goals, states, params.goal_radius);
        channels.write(marker_ch, t, markers.msg);
      }
      if (env.episode_done()[0]) {
        const double* m = env.metrics();
        ep.success_rate = m[0];
        ep.collision_rate = m[1];
        ep.steps = step;
        break;
      }
      // The policy's commands (a stopped robot's is zero, as the env holds it).
      int command[tb3::kRobots];
      policy.act(obs, command);
      actions.fill(0.0f);
      for (int r = 0; r < n; ++r) {
        actions[static_cast<size_t>(r) * tb3::kActionDim + static_cast<size_t>(command[r])] = 1.0f;
        if (env.outcome(0, r) == tb3::Outcome::kMoving) {
          command_velocity(params, command[r], &v[r], &w[r]);
        } else {
          v[r] = w[r] = 0.0;
        }
        channels.write(cmd_ch[r], t, make_twist(v[r], w[r]));
      }
      env.step(actions.data());
    }
    ep.end_ns = t;
    result.episodes.push_back(ep);
    start = t + kEpisodeGapNs;
  }
  writer.close();
  result.messages = writer.message_count();
  return result;
}

}  // namespace cimarl::ros2
