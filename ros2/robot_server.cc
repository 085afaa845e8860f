#include "ros2/robot_server.h"

#include <array>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <thread>

#include "common/dds/error.h"
#include "learner/evaluate.h"
#include "ros2/robot_messages.h"
#include "sim/env.h"
#include "sim/turtlebot3/nav_env.h"

namespace cimarl::ros2 {
namespace {

using Clock = std::chrono::steady_clock;

struct Command {
  double v = 0, w = 0;
  Clock::time_point at;
  uint64_t count = 0;
};

}  // namespace

SimRobotsOptions::Rate parse_rate(const std::string& name) {
  if (name == "realtime") return SimRobotsOptions::Rate::kRealtime;
  if (name == "commands") return SimRobotsOptions::Rate::kCommands;
  throw std::invalid_argument("--rate '" + name +
                              "': expected realtime (one step per 0.2 s) or commands (a step as "
                              "soon as every moving robot sent its command)");
}

void SimRobotsOptions::validate() const {
  if (robots.size() != static_cast<size_t>(sim::turtlebot3::kRobots)) {
    throw std::invalid_argument("--robots: " + std::to_string(robots.size()) +
                                " robots, the arena has " +
                                std::to_string(sim::turtlebot3::kRobots));
  }
  for (const std::string& ns : robots) check_name("--robots namespace", ns);
  if (beams < 8 || beams > 4096) {
    throw std::invalid_argument("--beams " + std::to_string(beams) + ": must be in 8..4096");
  }
  if (episodes < 0) throw std::invalid_argument("--episodes must be >= 0");
  if (!(command_timeout_s > 0 && command_timeout_s <= 3600)) {
    throw std::invalid_argument("--command-timeout must be in (0, 3600] s");
  }
  participant.validate();
}

SimRobotsResult run_sim_robots(const config::ExperimentConfig& cfg, const SimRobotsOptions& options,
                               const std::atomic<bool>& stop, std::FILE* out) {
  namespace tb3 = sim::turtlebot3;
  options.validate();
  if (cfg.scenario() != tb3::kScenarioName) {
    throw std::invalid_argument("config: scenario '" + cfg.scenario() + "' is not " +
                                tb3::kScenarioName + " (sim-robots serves the TurtleBot3 world)");
  }
  const dds::Participant participant(options.participant);
  const size_t n = options.robots.size();
  std::vector<std::unique_ptr<TopicWriter<LaserScan>>> scans;
  std::vector<std::unique_ptr<TopicWriter<Odometry>>> odoms;
  std::vector<std::unique_ptr<TopicWriter<PoseStamped>>> goals_out;
  std::vector<std::unique_ptr<CmdVelReader>> cmds;
  const dds_entity_t waitset =
      dds::check_entity(dds_create_waitset(participant.handle()), "creating the waitset");
  for (const std::string& ns : options.robots) {
    scans.push_back(std::make_unique<TopicWriter<LaserScan>>(participant, topic_name(ns, "scan"),
                                                             QosProfile::kSensorData));
    odoms.push_back(std::make_unique<TopicWriter<Odometry>>(participant, topic_name(ns, "odom"),
                                                            QosProfile::kDefault));
    goals_out.push_back(std::make_unique<TopicWriter<PoseStamped>>(
        participant, topic_name(ns, "goal_pose"), QosProfile::kDefault));
    cmds.push_back(std::make_unique<CmdVelReader>(participant, ns, options.cmd_vel));
    dds::check_return(dds_waitset_attach(waitset, cmds.back()->read_condition(), 0),
                      "attaching cmd_vel");
  }
  TopicWriter<TFMessage> tf_out(participant, topic_name("", "tf"), QosProfile::kTf);
  TopicWriter<MarkerArray> markers_out(participant, topic_name("", "goal_markers"),
                                       QosProfile::kDefault);

  if (options.rate == SimRobotsOptions::Rate::kCommands) {
    // Stepping on commands: the first scan and goal must not be lost to a driver still
    // discovering us (scan is best effort, both volatile), so wait for it to match.
    std::fprintf(out,
                 "sim-robots: waiting for a driver on every robot's scan, goal_pose and cmd_vel\n");
    std::fflush(out);
    for (size_t r = 0; r < n && !stop.load(); ++r) {
      while (!stop.load() && !(scans[r]->wait_for_readers(1, std::chrono::milliseconds(100)) &&
                               goals_out[r]->wait_for_readers(1, std::chrono::milliseconds(100)) &&
                               cmds[r]->wait_for_writers(1, std::chrono::milliseconds(100)))) {
      }
    }
  }
  std::vector<Command> latest(n);
  const auto drain = [&](dds_duration_t timeout) {
    dds_waitset_wait(waitset, nullptr, 0, timeout);
    const Clock::time_point now = Clock::now();
    for (size_t r = 0; r < n; ++r) {
      cmds[r]->take([&](double v, double w) {
        latest[r].v = v;
        latest[r].w = w;
        latest[r].at = now;
        ++latest[r].count;
      });
    }
  };

  SimRobotsResult result;
  ScanMessage scan;
  OdometryMessage odom;
  TfMessage tf;
  MarkerMessage markers;
  std::vector<float> ranges(static_cast<size_t>(options.beams));
  for (int e = 0; (options.episodes == 0 || e < options.episodes) && !stop.load(); ++e) {
    sim::EnvOptions eo = sim::env_options(cfg);
    eo.num_envs = 1;
    eo.threads = 1;
    eo.seed = options.seed;
    eo.stream_base = kEvalStreamBase + static_cast<uint64_t>(e);
    tb3::NavEnv env(eo);
    env.reset_all();  // as evaluation's rollout does: its episodes are the stream's second draw
    const tb3::NavParams& params = env.params();
    std::vector<std::array<double, 2>> goals(n);
    std::vector<GoalState> states(n, GoalState::kOpen);
    for (size_t r = 0; r < n; ++r) {
      goals[r] = {env.goal(0, static_cast<int>(r))[0], env.goal(0, static_cast<int>(r))[1]};
    }
    const int64_t episode_stamp = wall_time_ns();
    static const std::string kOdom = kOdomFrame;
    const auto publish_goals = [&]() {
      for (size_t r = 0; r < n; ++r) {
        PoseStamped g{};
        g.header.stamp = ros_time(episode_stamp);
        g.header.frame_id = const_cast<char*>(kOdom.c_str());
        g.pose.position.x = goals[r][0];
        g.pose.position.y = goals[r][1];
        g.pose.orientation.w = 1.0;
        goals_out[r]->write(g);
      }
    };
    publish_goals();
    std::fprintf(out, "episode %d: goals", e);
    for (size_t r = 0; r < n; ++r) {
      std::fprintf(out, " %s (%.3f, %.3f)", options.robots[r].c_str(), goals[r][0], goals[r][1]);
    }
    std::fprintf(out, "\n");
    std::fflush(out);
    // The goals first; commands that still arrive for the last episode are drained.
    const Clock::time_point settle_end =
        Clock::now() + std::chrono::milliseconds(options.settle_ms);
    while (Clock::now() < settle_end && !stop.load()) drain(DDS_MSECS(10));
    std::array<double, tb3::kRobots> v{}, w{};
    Clock::time_point tick = Clock::now();
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(params.control_period));
    bool markers_due = true;
    for (int step = 0; !stop.load(); ++step) {
      const int64_t stamp = wall_time_ns();
      std::vector<tb3::Pose2> poses(n);
      for (size_t r = 0; r < n; ++r) {
        const int ri = static_cast<int>(r);
        poses[r] = env.pose(0, ri);
        env.scan_beams(0, ri, options.beams, ranges.data());
        fill_scan(&scan, options.robots[r], stamp, ranges.data(), options.beams, params);
        fill_odometry(&odom, options.robots[r], stamp, poses[r], v[r], w[r]);
        odoms[r]->write(odom.msg);
        scans[r]->write(scan.msg);
      }
      fill_tf(&tf, options.robots, stamp, poses);
      tf_out.write(tf.msg);
      if (step % 25 == 0) publish_goals();  // for nodes that start late
      if (markers_due) {
        fill_goal_markers(&markers, options.robots, stamp, goals, states, params.goal_radius);
        markers_out.write(markers.msg);
        markers_due = false;
      }
      if (env.episode_done()[0]) {
        const double* m = env.metrics();
        std::fprintf(out, "episode %d: %d steps, success_rate %.3f, collision_rate %.3f\n", e, step,
                     m[0], m[1]);
        std::fflush(out);
        result.success_rate += m[0];
        result.collision_rate += m[1];
        result.steps_to_goal += m[2];
        ++result.episodes;
        break;
      }
      // The commands for this step.
      std::vector<uint64_t> seen(n);
      for (size_t r = 0; r < n; ++r) seen[r] = latest[r].count;
      if (options.rate == SimRobotsOptions::Rate::kRealtime) {
        tick += period;
        while (Clock::now() < tick && !stop.load()) {
          const auto left =
              std::chrono::duration_cast<std::chrono::nanoseconds>(tick - Clock::now());
          drain(std::max<dds_duration_t>(0, std::min<dds_duration_t>(left.count(), DDS_MSECS(50))));
        }
        const Clock::time_point now = Clock::now();
        for (size_t r = 0; r < n; ++r) {
          const bool recent = latest[r].count > 0 && now - latest[r].at < std::chrono::seconds(1);
          v[r] = recent ? latest[r].v : 0.0;
          w[r] = recent ? latest[r].w : 0.0;
        }
      } else {
        const Clock::time_point deadline =
            Clock::now() + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(options.command_timeout_s));
        for (;;) {
          bool all = true;
          for (size_t r = 0; r < n; ++r) {
            const bool moving = env.outcome(0, static_cast<int>(r)) == tb3::Outcome::kMoving;
            all = all && (!moving || latest[r].count > seen[r]);
          }
          if (all || stop.load()) break;
          if (Clock::now() >= deadline) {
            for (size_t r = 0; r < n; ++r) {
              if (latest[r].count == seen[r]) {
                latest[r].v = latest[r].w = 0;
                ++result.command_timeouts;
                std::fprintf(out, "episode %d step %d: no command from %s within %.1f s: zero\n", e,
                             step, options.robots[r].c_str(), options.command_timeout_s);
              }
            }
            break;
          }
          drain(DDS_MSECS(50));
        }
        for (size_t r = 0; r < n; ++r) {
          v[r] = latest[r].v;
          w[r] = latest[r].w;
        }
      }
      env.step_commands(0, v.data(), w.data());
      for (size_t r = 0; r < n; ++r) {
        const tb3::Outcome o = env.outcome(0, static_cast<int>(r));
        const GoalState s = o == tb3::Outcome::kReached    ? GoalState::kReached
                            : o == tb3::Outcome::kCollided ? GoalState::kCollided
                                                           : GoalState::kOpen;
        if (s != states[r]) {
          std::fprintf(out, "episode %d step %d: %s %s\n", e, step + 1, options.robots[r].c_str(),
                       s == GoalState::kReached ? "reached its goal" : "collided");
          std::fflush(out);
          states[r] = s;
          markers_due = true;
        }
        if (o != tb3::Outcome::kMoving) v[r] = w[r] = 0;  // odometry of a stopped robot
      }
    }
  }
  dds_delete(waitset);
  if (result.episodes > 0) {
    result.success_rate /= result.episodes;
    result.collision_rate /= result.episodes;
    result.steps_to_goal /= result.episodes;
  }
  return result;
}

}  // namespace cimarl::ros2
