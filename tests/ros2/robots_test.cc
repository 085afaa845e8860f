// The robot path over ROS 2 topics with a trained TurtleBot3 policy: `cimarl sim-robots` and
// `cimarl drive` as two processes over loopback DDS against `cimarl eval` of the same
// checkpoint on the same episodes (360- and 230-beam lidars), `cimarl record`'s episodes
// against eval's, and drive's safety rules with this test as the robots (stale scan, SIGTERM,
// a checkpoint of another scenario).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dds/participant.h"
#include "ros2/endpoint.h"
#include "ros2/robot_messages.h"
#include "ros2/robot_topics.h"
#include "tests/ros2/child_process.h"
#include "tests/support/run_cli.h"
#include "tests/support/test_domains.h"

namespace cimarl::ros2 {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using testing::ChildProcess;

// One trained checkpoint for the suite: the task's DDPG settings, 600 episodes (as
// tests/cli/train_eval_turtlebot3_cli_test.cc; about 0.9 greedy success).
class Ros2Robots : public ::testing::Test {
 protected:
  // The checkpoint is trained once per build of cimarl and kept in the build's test folder:
  // ctest runs each test case in its own process, and training is deterministic.
  static void SetUpTestSuite() {
    dir_ = (std::filesystem::temp_directory_path() /
            ("cimarl_ros2_robots_" + std::to_string(::getpid())))
               .string();
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    const std::string cache = CIMARL_ROS2_TEST_CACHE;
    std::filesystem::create_directories(cache);
    const int lock = ::open((cache + "/lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    ::flock(lock, LOCK_EX);  // one process trains, the others wait for it
    const auto binary = std::filesystem::path(CIMARL_BINARY);
    const std::string key =
        std::to_string(std::filesystem::file_size(binary)) + " " +
        std::to_string(std::filesystem::last_write_time(binary).time_since_epoch().count());
    std::string stored;
    std::getline(std::ifstream(cache + "/key"), stored);
    if (stored == key && std::filesystem::exists(run() + "/checkpoints")) {
      train_ = {0, "cached"};
    } else {
      std::filesystem::remove_all(run());
      train_ =
          cimarl::testing::run_cimarl("train " + config() + " --episodes 600 --seed 7 --out " +
                                      run() + " --set train.eval_every_episodes=0 --no-progress");
      if (train_.exit_code == 0) std::ofstream(cache + "/key") << key << "\n";
    }
    ::close(lock);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  void SetUp() override { ASSERT_EQ(train_.exit_code, 0) << train_.output; }

  static std::string run() { return std::string(CIMARL_ROS2_TEST_CACHE) + "/trained_tb3"; }
  static std::string config() {
    return std::string(CIMARL_SOURCE_DIR) + "/configs/ddpg_turtlebot3_nav.pbtxt";
  }
  static std::string domain() { return std::to_string(test_support::test_domain(10)); }
  static json eval(int episodes) {
    const auto r = cimarl::testing::run_cimarl("eval " + run() + " --episodes " +
                                               std::to_string(episodes) + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return json::parse(cimarl::testing::last_line(r.output));
  }
  // sim-robots stepping on commands and drive acting on each scan; sim-robots' summary.
  static json closed_loop(int episodes, int beams, const std::vector<std::string>& drive_extra,
                          const std::string& tag) {
    std::vector<std::string> drive_args = {"drive",          run(), "--domain",       domain(),
                                           "--control-rate", "0",   "--status-every", "0"};
    drive_args.insert(drive_args.end(), drive_extra.begin(), drive_extra.end());
    ChildProcess drive(drive_args, dir_ + "/drive_" + tag + ".log");
    ChildProcess sim({"sim-robots", config(), "--domain", domain(), "--rate", "commands",
                      "--episodes", std::to_string(episodes), "--beams", std::to_string(beams)},
                     dir_ + "/sim_" + tag + ".log");
    EXPECT_TRUE(drive.started() && sim.started());
    const int sim_code = sim.wait(seconds(240));
    drive.signal(SIGTERM);
    const int drive_code = drive.wait(seconds(30));
    EXPECT_EQ(sim_code, 0) << sim.output();
    EXPECT_EQ(drive_code, 0) << drive.output();
    std::printf("%s: %s\n", tag.c_str(), cimarl::testing::last_line(sim.output()).c_str());
    try {
      return json::parse(cimarl::testing::last_line(sim.output()));
    } catch (const std::exception&) {
      ADD_FAILURE() << sim.output();
      return json::object();
    }
  }

  static std::string dir_;
  static cimarl::testing::RunResult train_;
};
std::string Ros2Robots::dir_;
cimarl::testing::RunResult Ros2Robots::train_;

// A test participant playing the three robots: scans and odometry out, commands in.
class FakeRobots {
 public:
  FakeRobots(int domain, CmdVelType type) : participant_(options(domain)) {
    for (const char* ns : {"tb3_0", "tb3_1", "tb3_2"}) {
      scans_.push_back(std::make_unique<TopicWriter<LaserScan>>(
          participant_, topic_name(ns, "scan"), QosProfile::kSensorData));
      odoms_.push_back(std::make_unique<TopicWriter<Odometry>>(participant_, topic_name(ns, "odom"),
                                                               QosProfile::kDefault));
      cmds_.push_back(std::make_unique<CmdVelReader>(participant_, ns, type));
      names_.emplace_back(ns);
    }
    commands_.resize(3);
  }
  // Each robot at rest 1.5 m from its goal, free space around (2 m readings).
  void publish(bool scan) {
    const tb3::NavParams params;
    std::vector<float> ranges(360, 2.0f);
    for (size_t r = 0; r < 3; ++r) {
      const int64_t t = wall_time_ns();
      if (scan) {
        fill_scan(&scan_, names_[r], t, ranges.data(), 360, params);
        scans_[r]->write(scan_.msg);
      }
      fill_odometry(&odom_, names_[r], t, tb3::Pose2{-1.0 + r, 0.0, 0.0}, 0, 0);
      odoms_[r]->write(odom_.msg);
    }
  }
  void take() {
    for (size_t r = 0; r < 3; ++r) {
      cmds_[r]->take([&](double v, double w) { commands_[r].push_back({v, w}); });
    }
  }
  bool matched() const {
    for (size_t r = 0; r < 3; ++r) {
      if (!cmds_[r]->wait_for_writers(1, milliseconds(10))) return false;
      if (!scans_[r]->wait_for_readers(1, milliseconds(10))) return false;
    }
    return true;
  }
  std::vector<std::vector<std::array<double, 2>>> commands_;

 private:
  static dds::ParticipantOptions options(int domain) {
    dds::ParticipantOptions o;
    o.domain_id = domain;
    return o;
  }
  dds::Participant participant_;
  std::vector<std::unique_ptr<TopicWriter<LaserScan>>> scans_;
  std::vector<std::unique_ptr<TopicWriter<Odometry>>> odoms_;
  std::vector<std::unique_ptr<CmdVelReader>> cmds_;
  std::vector<std::string> names_;
  ScanMessage scan_;
  OdometryMessage odom_;
};

std::string goals_file(const std::string& dir) {
  std::string path = dir + "/goals.txt";
  std::ofstream(path) << "# x y per robot (odom frame)\n0.5 0\n1.5, 0\n2.5 0\n";
  return path;
}

bool zero(const std::array<double, 2>& c) { return c[0] == 0 && c[1] == 0; }

TEST_F(Ros2Robots, RecordedEpisodesAreEvalsEpisodes) {
  const auto rec =
      cimarl::testing::run_cimarl("record " + run() + " --out " + dir_ + "/e.mcap --episodes 10");
  ASSERT_EQ(rec.exit_code, 0) << rec.output;
  const json e = eval(10);
  char expect[128];
  std::snprintf(expect, sizeof expect, "success_rate %.3f, collision_rate %.3f",
                e["success_rate"].get<double>(), e["collision_rate"].get<double>());
  EXPECT_NE(rec.output.find(expect), std::string::npos) << rec.output << "\neval: " << e.dump();
}

// Without the collision-range stop, a 360-beam lidar (every 15th reading at a simulator beam's
// angle) and lockstep stepping give exactly eval's episodes.
TEST_F(Ros2Robots, ClosedLoopWith360BeamsIsEvalExactlyWithoutTheProximityStop) {
  const json e = eval(10);
  const json c = closed_loop(10, 360, {"--collision-range", "0"}, "exact360");
  EXPECT_EQ(c.value("episodes", 0), 10);
  EXPECT_EQ(c.value("command_timeouts", -1), 0);
  EXPECT_NEAR(c.value("success_rate", -1.0), e["success_rate"].get<double>(), 1e-6);
  EXPECT_NEAR(c.value("collision_rate", -1.0), e["collision_rate"].get<double>(), 1e-6);
  EXPECT_NEAR(c.value("steps_to_goal", -1.0), e["steps_to_goal_mean"].get<double>(), 1e-3);
}

// With drive's defaults (the proximity stop on) and a 360- or a 230-beam lidar: within 0.1
// (3 of 30 robots) of eval's rates. They differ because the stop below 0.13 m turns some of
// eval's collisions into stopped robots, and 230 readings are not at the simulator's beam
// angles (the nearest is up to 0.8 degrees off), so some observations and commands differ.
TEST_F(Ros2Robots, ClosedLoopAgreesWithEvalFor360And230BeamScans) {
  const json e = eval(10);
  for (const int beams : {360, 230}) {
    const json c = closed_loop(10, beams, {}, "beams" + std::to_string(beams));
    EXPECT_EQ(c.value("episodes", 0), 10) << beams;
    EXPECT_NEAR(c.value("success_rate", -1.0), e["success_rate"].get<double>(), 0.1) << beams;
    EXPECT_NEAR(c.value("collision_rate", -1.0), e["collision_rate"].get<double>(), 0.1) << beams;
  }
}

TEST_F(Ros2Robots, AStaleScanStopsEveryRobotAndSigtermLeavesAStop) {
  FakeRobots robots(test_support::test_domain(11), CmdVelType::kStamped);
  ChildProcess drive(
      {"drive", run(), "--domain", std::to_string(test_support::test_domain(11)), "--goals",
       goals_file(dir_), "--cmd-vel", "stamped", "--stale-ms", "300", "--status-every", "0.5"},
      dir_ + "/drive_stale.log");
  ASSERT_TRUE(drive.started());
  // Bounded waits throughout: discovery, then fresh data until every robot is driven.
  const auto bound = std::chrono::steady_clock::now() + seconds(60);
  while (!robots.matched() && std::chrono::steady_clock::now() < bound) {
  }
  ASSERT_TRUE(robots.matched()) << drive.output();
  auto driven = [&] {
    for (const auto& c : robots.commands_) {
      if (c.empty() || zero(c.back())) return false;
    }
    return true;
  };
  while (!driven() && std::chrono::steady_clock::now() < bound) {
    robots.publish(true);
    std::this_thread::sleep_for(milliseconds(50));
    robots.take();
  }
  ASSERT_TRUE(driven()) << drive.output();
  // The scan stops, odometry goes on: each robot gets its stop and only stops after it.
  std::vector<size_t> at_last_scan;
  for (const auto& c : robots.commands_) at_last_scan.push_back(c.size());
  auto stopped = [&] {
    for (const auto& c : robots.commands_) {
      if (c.empty() || !zero(c.back())) return false;
    }
    return true;
  };
  const auto t0 = std::chrono::steady_clock::now();
  while (!stopped() && std::chrono::steady_clock::now() < bound) {
    robots.publish(false);
    std::this_thread::sleep_for(milliseconds(50));
    robots.take();
  }
  ASSERT_TRUE(stopped()) << drive.output();
  std::printf(
      "stale scan: stops %.0f ms after the last scan (stale after 300 ms, 200 ms period)\n",
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  for (size_t r = 0; r < 3; ++r) {
    const auto& c = robots.commands_[r];
    size_t moving_after = 0, first_zero = c.size();
    for (size_t k = at_last_scan[r]; k < c.size(); ++k) {
      if (!zero(c[k])) ++moving_after;
      if (zero(c[k]) && first_zero == c.size()) first_zero = k;
    }
    // At 5 Hz at most two ticks fall within the 300 ms the last scan stays fresh.
    EXPECT_LE(moving_after, 2u) << "robot " << r;
    for (size_t k = first_zero; k < c.size(); ++k) EXPECT_TRUE(zero(c[k])) << "robot " << r;
  }
  EXPECT_NE(drive.output().find("stale"), std::string::npos) << drive.output();
  // Fresh data again: driven again; then SIGTERM: every robot's last command is zero.
  while (!driven() && std::chrono::steady_clock::now() < bound) {
    robots.publish(true);
    std::this_thread::sleep_for(milliseconds(50));
    robots.take();
  }
  ASSERT_TRUE(driven()) << drive.output();
  drive.signal(SIGTERM);
  EXPECT_EQ(drive.wait(seconds(30)), 0) << drive.output();
  // drive waited for the stops to be acknowledged before exiting: they are here.
  robots.take();
  for (size_t r = 0; r < 3; ++r) {
    ASSERT_FALSE(robots.commands_[r].empty());
    EXPECT_TRUE(zero(robots.commands_[r].back())) << "robot " << r;
  }
  EXPECT_NE(drive.output().find("the last command to every robot was zero"), std::string::npos);
}

TEST_F(Ros2Robots, ACheckpointOfAnotherScenarioIsRefusedAtStart) {
  const std::string particle = dir_ + "/particle";
  const auto train = cimarl::testing::run_cimarl(
      "train " + std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt" +
      " --episodes 2 --out " + particle + " --no-progress");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  ChildProcess drive({"drive", particle, "--domain", domain(), "--status-every", "0"},
                     dir_ + "/drive_particle.log");
  EXPECT_EQ(drive.wait(seconds(60)), 2);
  EXPECT_NE(drive.output().find("scenario 'simple_spread' is not turtlebot3_nav"),
            std::string::npos)
      << drive.output();
}

TEST(Ros2Drive, BadFlagsAreRefusedNamingThem) {
  const auto robots = cimarl::testing::run_cimarl("drive x --robots tb3_0,tb3_1");
  EXPECT_EQ(robots.exit_code, 2);
  EXPECT_NE(robots.output.find("--robots 'tb3_0,tb3_1': 2 robots"), std::string::npos)
      << robots.output;
  const auto cmd = cimarl::testing::run_cimarl("drive x --cmd-vel jazzy");
  EXPECT_NE(cmd.output.find("--cmd-vel 'jazzy'"), std::string::npos) << cmd.output;
  const auto rate = cimarl::testing::run_cimarl("sim-robots x --rate fast");
  EXPECT_NE(rate.output.find("--rate 'fast'"), std::string::npos) << rate.output;
  for (const char* c : {"drive --help", "sim-robots --help", "record --help"}) {
    EXPECT_EQ(cimarl::testing::run_cimarl(c).exit_code, 0) << c;
  }
}

}  // namespace
}  // namespace cimarl::ros2
