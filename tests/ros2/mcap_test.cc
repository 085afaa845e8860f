// MCAP files (ros2/mcap.h) and `cimarl record`: our files read by an independent reader
// (@mcap/core: summary, chunk and message indexes, every CRC) with every message decoded by
// Foxglove's ROS 2 codec from the file's own schema; our reader reports a truncated or
// damaged file instead of returning what it could read; record's episodes are eval's.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/files.h"
#include "ros2/cdr.h"
#include "ros2/mcap.h"
#include "ros2/msg_definitions.h"
#include "ros2/robot_messages.h"
#include "tests/ros2/node_codec.h"
#include "tests/support/run_cli.h"

namespace cimarl::ros2 {
namespace {

using nlohmann::json;

std::string temp_dir() {
  std::string d = testing::temp_dir("mcap");
  EXPECT_FALSE(d.empty());
  return d;
}

// A file of `n` Twist messages on two channels, in chunks of about `chunk` bytes.
void write_twists(const std::string& path, int n, size_t chunk) {
  McapWriter w(path, "ros2", "cimarl test", chunk);
  const uint16_t schema =
      w.add_schema("geometry_msgs/msg/Twist", "ros2msg", ros2msg_schema("geometry_msgs/msg/Twist"));
  const uint16_t a = w.add_channel(schema, "/tb3_0/cmd_vel", "cdr");
  const uint16_t b = w.add_channel(schema, "/tb3_1/cmd_vel", "cdr");
  for (int i = 0; i < n; ++i) {
    const std::vector<uint8_t> bytes = serialize(make_twist(0.01 * i, -0.5 * i));
    w.write_message(i % 2 == 0 ? a : b, 1000000000ull + 200000000ull * i, 0, bytes.data(),
                    bytes.size());
  }
  w.close();
}

json mcap_check(const std::string& path, int* exit_code) {
  const auto r = testing::run_node("mcap_check.js", path);
  *exit_code = r.exit_code;
  try {
    return json::parse(cimarl::testing::last_line(r.output));
  } catch (const std::exception&) {
    return json{{"problems", {r.output}}};
  }
}

class Ros2Mcap : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(testing::node_missing(), "");
    dir_ = temp_dir();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(Ros2Mcap, OurFilesReadBackInMcapCoreWithIndexesAndCrcs) {
  const std::string path = dir_ + "/twists.mcap";
  write_twists(path, 101, 300);
  const McapContents ours = read_mcap(path);
  EXPECT_EQ(ours.messages.size(), 101u);
  EXPECT_GT(ours.chunk_count, 5u);
  EXPECT_EQ(ours.profile, "ros2");
  ASSERT_EQ(ours.channels.size(), 2u);
  EXPECT_EQ(ours.channels.at(1).topic, "/tb3_1/cmd_vel");
  EXPECT_EQ(ours.schemas.at(1).encoding, "ros2msg");
  EXPECT_EQ(ours.messages[3].sequence, 1u);  // per channel
  int code = 0;
  const json got = mcap_check(path, &code);
  EXPECT_EQ(code, 0) << got.dump();
  EXPECT_EQ(got.value("chunks", 0), static_cast<int>(ours.chunk_count));
  EXPECT_EQ(got.value("decoded", 0), 101);
  EXPECT_EQ(got.value("streamed_messages", 0), 101);
  EXPECT_EQ(got["topics"]["/tb3_0/cmd_vel"], 51);
  EXPECT_EQ(got["first"]["/tb3_1/cmd_vel"]["angular"]["z"], -0.5);
  EXPECT_EQ(got["first"]["/tb3_1/cmd_vel"]["linear"]["x"], 0.01);
}

TEST_F(Ros2Mcap, ATruncatedFileIsReportedNotSilentlyCut) {
  const std::string path = dir_ + "/twists.mcap";
  write_twists(path, 40, 200);
  const std::string whole = read_file(path);
  int checked = 0;
  for (size_t keep = 9; keep < whole.size(); keep += 1 + keep / 7) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << whole.substr(0, keep);
    try {
      read_mcap(path);
      ADD_FAILURE() << "a file cut to " << keep << " of " << whole.size() << " bytes was read";
    } catch (const McapError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find("truncated"), std::string::npos) << keep << ": " << what;
    }
    ++checked;
  }
  EXPECT_GT(checked, 20);
}

TEST_F(Ros2Mcap, DamagedChunksAndSummariesAreReported) {
  const std::string path = dir_ + "/twists.mcap";
  write_twists(path, 10, 1 << 20);
  const std::string whole = read_file(path);
  // A byte of the last message (inside the one chunk) and one of the summary.
  const McapContents ours = read_mcap(path);
  const size_t in_chunk = whole.find(ours.messages.back().data) + 10;
  std::string damaged = whole;
  damaged[in_chunk] = static_cast<char>(damaged[in_chunk] ^ 0x40);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
  try {
    read_mcap(path);
    FAIL() << "a damaged chunk was read";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("chunk CRC"), std::string::npos) << e.what();
  }
  damaged = whole;
  const size_t in_summary = whole.size() - 8 - 29 - 20;
  damaged[in_summary] = static_cast<char>(damaged[in_summary] ^ 0x01);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << damaged;
  EXPECT_THROW(read_mcap(path), McapError);
}

// `cimarl record` on a short run's checkpoint, and `cimarl eval` of the same checkpoint.
class Ros2Record : public Ros2Mcap {
 protected:
  static void SetUpTestSuite() {
    run_ = std::filesystem::temp_directory_path() /
           ("cimarl_ros2_record_" + std::to_string(::getpid()));
    std::filesystem::remove_all(run_);
    train_ = cimarl::testing::run_cimarl(
        "train " + std::string(CIMARL_SOURCE_DIR) + "/configs/ddpg_turtlebot3_nav.pbtxt" +
        " --episodes 8 --seed 3 --out " + run_.string() +
        " --set train.batch_size=64 --set train.warmup_transitions=128 --set "
        "train.steps_per_update=25 --set network.hidden=32 --no-progress");
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(run_); }
  static std::filesystem::path run_;
  static cimarl::testing::RunResult train_;
};
std::filesystem::path Ros2Record::run_;
cimarl::testing::RunResult Ros2Record::train_;

TEST_F(Ros2Record, EpisodesAreEvalsAndEveryMessageDecodesInTheRos2Codec) {
  ASSERT_EQ(train_.exit_code, 0) << train_.output;
  const std::string out = dir_ + "/episodes.mcap";
  const auto rec = cimarl::testing::run_cimarl("record " + run_.string() + " --out " + out +
                                               " --episodes 3 --seed 5");
  ASSERT_EQ(rec.exit_code, 0) << rec.output;
  const auto eval =
      cimarl::testing::run_cimarl("eval " + run_.string() + " --episodes 3 --seed 5 --json");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const json e = json::parse(cimarl::testing::last_line(eval.output));
  char expect[128];
  std::snprintf(expect, sizeof expect, "success_rate %.3f, collision_rate %.3f",
                e["success_rate"].get<double>(), e["collision_rate"].get<double>());
  EXPECT_NE(rec.output.find(expect), std::string::npos) << rec.output << "\neval: " << eval.output;

  const McapContents ours = read_mcap(out);
  int code = 0;
  const json got = mcap_check(out, &code);
  ASSERT_EQ(code, 0) << got.dump().substr(0, 4000);
  EXPECT_EQ(got["decoded"].get<size_t>(), ours.messages.size());
  for (const char* topic :
       {"/tb3_0/scan", "/tb3_1/odom", "/tb3_2/cmd_vel", "/tf", "/goal_markers"}) {
    EXPECT_GT(got["topics"][topic].get<int>(), 0) << topic;
  }
  EXPECT_EQ(got["schemas"]["/tb3_0/scan"], "sensor_msgs/msg/LaserScan ros2msg cdr");
  EXPECT_EQ(got["schemas"]["/tf"], "tf2_msgs/msg/TFMessage ros2msg cdr");
  // A TurtleBot3 lidar's scan: a full turn, inf where nothing is within range.
  const json& scan = got["first"]["/tb3_0/scan"];
  EXPECT_EQ(scan["ranges"].size(), 24u);
  EXPECT_EQ(scan["header"]["frame_id"], "tb3_0/base_scan");
  EXPECT_EQ(scan["header"]["stamp"]["sec"], 1);
  const json& odom = got["first"]["/tb3_1/odom"];
  EXPECT_EQ(odom["pose"]["pose"]["position"]["x"], 1.2);  // tb3_1's start
  EXPECT_EQ(got["first"]["/tf"]["transforms"].size(), 6u);
  EXPECT_EQ(got["first"]["/goal_markers"]["markers"].size(), 6u);
  // Each robot: one command per control step, one scan per step plus the first.
  EXPECT_EQ(got["topics"]["/tb3_0/scan"].get<int>(),
            got["topics"]["/tb3_0/cmd_vel"].get<int>() + 3);
}

TEST_F(Ros2Record, ACheckpointOfAnotherScenarioIsRefused) {
  const std::string particle = dir_ + "/particle";
  const auto train = cimarl::testing::run_cimarl(
      "train " + std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt" +
      " --episodes 2 --out " + particle + " --no-progress");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const auto rec = cimarl::testing::run_cimarl("record " + particle + " --out " + dir_ + "/x.mcap");
  EXPECT_NE(rec.exit_code, 0);
  EXPECT_NE(rec.output.find("scenario 'simple_spread' is not turtlebot3_nav"), std::string::npos)
      << rec.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x.mcap"));
}

}  // namespace
}  // namespace cimarl::ros2
