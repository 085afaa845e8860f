#include "ros2/driver.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <spdlog/spdlog.h>
#include "common/dds/error.h"
#include "ros2/observation.h"

namespace cimarl::ros2 {
namespace {

using Clock = std::chrono::steady_clock;

struct Robot {
  std::string ns;
  std::unique_ptr<TopicReader<LaserScan>> scan_reader;
  std::unique_ptr<TopicReader<Odometry>> odom_reader;
  std::unique_ptr<TopicReader<PoseStamped>> goal_reader;
  std::unique_ptr<CmdVelWriter> cmd;
  // Newest data.
  std::optional<ResampledScan> scan;
  std::optional<tb3::Pose2> pose;
  std::optional<std::array<double, 2>> goal;
  Clock::time_point scan_at, odom_at, command_at;
  bool new_scan = false;
  // Last command sent (the observation's last command).
  double v = 0, w = 0;
  std::string state = "no goal";
  double distance = 0;
  uint64_t scans = 0, commands = 0, bad_scans = 0;
};

int64_t age_ms(Clock::time_point now, Clock::time_point then) {
  return std::chrono::duration_cast<std::chrono::milliseconds>(now - then).count();
}

}  // namespace

void DriveOptions::validate() const {
  if (robots.size() != static_cast<size_t>(tb3::kRobots)) {
    throw std::invalid_argument("--robots: " + std::to_string(robots.size()) +
                                " robots, the TurtleBot3 policy drives " +
                                std::to_string(tb3::kRobots));
  }
  for (const std::string& ns : robots) check_name("--robots namespace", ns);
  if (stale_ms < 1 || stale_ms > 60000) {
    throw std::invalid_argument("--stale-ms " + std::to_string(stale_ms) + ": must be in 1..60000");
  }
  if (!(control_rate_hz == 0 || (control_rate_hz >= 0.1 && control_rate_hz <= 100))) {
    throw std::invalid_argument("--control-rate " + std::to_string(control_rate_hz) +
                                ": must be 0 (on each scan) or in 0.1..100 Hz");
  }
  if (!(collision_range >= 0 && collision_range < 3.5)) {
    throw std::invalid_argument("--collision-range " + std::to_string(collision_range) +
                                ": must be in [0, 3.5) m");
  }
  if (!(status_every_s >= 0)) {
    throw std::invalid_argument("--status-every " + std::to_string(status_every_s) +
                                ": must be >= 0");
  }
  participant.validate();
}

std::vector<std::array<double, 2>> read_goals_file(const std::string& path, size_t robots) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--goals " + path + ": cannot be read");
  std::vector<std::array<double, 2>> goals;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    line = line.substr(0, line.find('#'));
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream s(line);
    std::array<double, 2> g{};
    if (!(s >> g[0])) continue;  // blank
    std::string rest;
    if (!(s >> g[1]) || (s >> rest) || !std::isfinite(g[0]) || !std::isfinite(g[1])) {
      throw std::invalid_argument(path + ":" + std::to_string(number) + ": '" + line +
                                  "' is not 'x y' (metres, the odom frame)");
    }
    goals.push_back(g);
  }
  if (goals.size() != robots) {
    throw std::invalid_argument(path + ": " + std::to_string(goals.size()) +
                                " goals, --robots has " + std::to_string(robots) +
                                " (one 'x y' line per robot, in order)");
  }
  return goals;
}

int run_drive(TurtleBot3Policy& policy, const DriveOptions& options, const std::atomic<bool>& stop,
              std::FILE* out) {
  options.validate();
  const tb3::NavParams params;  // the simulator's robot, sensor and rules
  std::vector<std::array<double, 2>> file_goals;
  if (!options.goals_file.empty()) {
    file_goals = read_goals_file(options.goals_file, options.robots.size());
  }
  const dds::Participant participant(options.participant);
  std::vector<Robot> robots(options.robots.size());
  const dds_entity_t waitset =
      dds::check_entity(dds_create_waitset(participant.handle()), "creating the drive's waitset");
  for (size_t r = 0; r < robots.size(); ++r) {
    Robot& robot = robots[r];
    robot.ns = options.robots[r];
    robot.scan_reader = std::make_unique<TopicReader<LaserScan>>(
        participant, topic_name(robot.ns, "scan"), QosProfile::kSensorData);
    robot.odom_reader = std::make_unique<TopicReader<Odometry>>(
        participant, topic_name(robot.ns, "odom"), QosProfile::kDefault);
    if (file_goals.empty()) {
      robot.goal_reader = std::make_unique<TopicReader<PoseStamped>>(
          participant, topic_name(robot.ns, "goal_pose"), QosProfile::kDefault);
      dds::check_return(dds_waitset_attach(waitset, robot.goal_reader->read_condition(), 0),
                        "attaching goal_pose");
    } else {
      robot.goal = file_goals[r];
    }
    robot.cmd = std::make_unique<CmdVelWriter>(participant, robot.ns, options.cmd_vel);
    dds::check_return(dds_waitset_attach(waitset, robot.scan_reader->read_condition(), 0),
                      "attaching scan");
    dds::check_return(dds_waitset_attach(waitset, robot.odom_reader->read_condition(), 0),
                      "attaching odom");
  }
  spdlog::info("drive: {} robots ({}), policy {} ({} episodes of {}), cmd_vel {}, stale {} ms, {}",
               robots.size(), options.robots[0] + ",...", policy.path(), policy.episodes(),
               policy.config().algorithm(),
               options.cmd_vel == CmdVelType::kTwist ? "Twist" : "TwistStamped", options.stale_ms,
               options.control_rate_hz > 0
                   ? "on each scan, at most " + fmt::format("{:g}", options.control_rate_hz) + " Hz"
                   : std::string("on every scan"));

  const bool on_scan = options.control_rate_hz == 0;
  // The safety tick runs at the control rate (5 Hz when acting on every scan).
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / (on_scan ? 5.0 : options.control_rate_hz)));
  const auto min_gap = std::chrono::duration_cast<Clock::duration>(0.8 * period);
  Clock::time_point next_tick = Clock::now() + period;
  Clock::time_point next_status = Clock::now();
  std::array<float, tb3::kRobots * tb3::kObsDim> obs{};
  const auto control = [&](const std::vector<size_t>& which, Clock::time_point now) {
    std::vector<size_t> driving;
    for (size_t r : which) {
      Robot& robot = robots[r];
      if (!robot.goal) {
        robot.state = "no goal";
      } else if (!robot.scan || !robot.pose || age_ms(now, robot.scan_at) > options.stale_ms ||
                 age_ms(now, robot.odom_at) > options.stale_ms) {
        robot.state = "stale";
      } else {
        const double dx = (*robot.goal)[0] - robot.pose->x, dy = (*robot.goal)[1] - robot.pose->y;
        robot.distance = std::sqrt(dx * dx + dy * dy);
        if (robot.distance < params.goal_radius) {
          robot.state = "reached";
        } else if (robot.scan->min_range < options.collision_range) {
          robot.state = "too close";
        } else {
          robot.state = "driving";
          robot_observation(params, *robot.scan, *robot.pose, robot.goal->data(), robot.v, robot.w,
                            obs.data() + r * tb3::kObsDim);
          driving.push_back(r);
          continue;
        }
      }
      robot.v = robot.w = 0;
      robot.cmd->write(0, 0, wall_time_ns());
      robot.command_at = now;
      ++robot.commands;
    }
    if (driving.empty()) return;
    int command[tb3::kRobots];
    policy.act(obs.data(), command);
    for (size_t r : driving) {
      Robot& robot = robots[r];
      command_velocity(params, command[r], &robot.v, &robot.w);
      robot.cmd->write(robot.v, robot.w, wall_time_ns());
      robot.command_at = now;
      ++robot.commands;
    }
  };

  while (!stop.load()) {
    const Clock::time_point now0 = Clock::now();
    const auto wait =
        std::max<Clock::duration>(Clock::duration(0), std::min(next_tick, next_status) - now0);
    // Short waits so that a stop request is seen within 50 ms.
    const dds_duration_t timeout = std::min<dds_duration_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count(), DDS_MSECS(50));
    dds::check_return(dds_waitset_wait(waitset, nullptr, 0, timeout), "waiting for robot data");
    const Clock::time_point now = Clock::now();
    std::vector<size_t> fresh;
    for (size_t r = 0; r < robots.size(); ++r) {
      Robot& robot = robots[r];
      robot.scan_reader->take([&](const LaserScan& s, const dds_sample_info_t&) {
        try {
          robot.scan = resample_scan(s, params);
          robot.scan_at = now;
          robot.new_scan = true;
          ++robot.scans;
        } catch (const std::invalid_argument& e) {
          if (robot.bad_scans++ == 0) {
            spdlog::warn("drive: {}/scan refused: {}", robot.ns, e.what());
          }
        }
      });
      robot.odom_reader->take([&](const Odometry& o, const dds_sample_info_t&) {
        robot.pose = odometry_pose(o);
        robot.odom_at = now;
      });
      if (robot.goal_reader) {
        robot.goal_reader->take([&](const PoseStamped& g, const dds_sample_info_t&) {
          robot.goal = std::array<double, 2>{g.pose.position.x, g.pose.position.y};
        });
      }
      // A robot acts on its new scan (the lidar's 5 Hz is the control rate), but not sooner
      // than 0.8 periods after its last command (a faster lidar waits).
      if (robot.new_scan && robot.pose && (on_scan || now - robot.command_at >= min_gap)) {
        robot.new_scan = false;
        fresh.push_back(r);
      }
    }
    if (!fresh.empty()) control(fresh, now);
    if (now >= next_tick) {
      // The safety tick: a robot whose data went stale (or stays stale) is stopped, at every
      // tick until data comes again.
      std::vector<size_t> stale;
      for (size_t r = 0; r < robots.size(); ++r) {
        Robot& robot = robots[r];
        const bool old = !robot.scan || age_ms(now, robot.scan_at) > options.stale_ms ||
                         !robot.pose || age_ms(now, robot.odom_at) > options.stale_ms;
        if (old && (robot.scan || robot.pose)) stale.push_back(r);
      }
      if (!stale.empty()) control(stale, now);
      next_tick += period;
      if (next_tick < now) next_tick = now + period;
    }
    if (options.status_every_s > 0 && now >= next_status) {
      for (const Robot& robot : robots) {
        std::fprintf(
            out, "%s: %-9s goal %s  cmd %+.2f m/s %+.2f rad/s  scan %s  odom %s\n",
            robot.ns.c_str(), robot.state.c_str(),
            robot.goal ? (std::to_string(robot.distance).substr(0, 5) + " m").c_str() : "none",
            robot.v, robot.w,
            robot.scan ? (std::to_string(age_ms(now, robot.scan_at)) + " ms").c_str() : "none",
            robot.pose ? (std::to_string(age_ms(now, robot.odom_at)) + " ms").c_str() : "none");
      }
      std::fflush(out);
      next_status = now + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(options.status_every_s));
    }
  }
  // The last message to every robot is a stop.
  for (Robot& robot : robots) robot.cmd->write(0, 0, wall_time_ns());
  for (Robot& robot : robots) {
    if (!robot.cmd->wait_for_acks(std::chrono::seconds(1))) {
      spdlog::warn("drive: {}: the stop was not acknowledged within 1 s", robot.ns);
    }
  }
  dds_delete(waitset);
  std::fprintf(out, "drive: stopped; the last command to every robot was zero\n");
  std::fflush(out);
  return 0;
}

}  // namespace cimarl::ros2
