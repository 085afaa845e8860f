// A short `cimarl train` run writes TensorBoard events under <run>/tb/train/ with the
// metrics.csv values as tags, and `cimarl tb-dump` prints them, reporting truncation and
// corruption.
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/files.h"
#include "common/tensorboard/event_reader.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::run_cimarl;

class TensorBoardCli : public ::testing::Test {
 protected:
  // One short CIMADDPG run on sparse_spread, shared by the tests.
  static void SetUpTestSuite() {
    dir_ =
        (std::filesystem::temp_directory_path() / ("cimarl_tb_cli_" + std::to_string(::getpid())))
            .string();
    std::filesystem::remove_all(dir_);
    make_dirs(dir_);
    const std::string cfg =
        std::string(CIMARL_SOURCE_DIR) + "/configs/cimaddpg_sparse_spread.pbtxt";
    const auto r = run_cimarl("train " + cfg + " --episodes 30 --seed 5 --out " + dir_ +
                              "/run --set train.batch_size=64 --set train.warmup_transitions=200"
                              " --set train.log_every_episodes=10 --no-progress");
    train_output_ = r.output;
    train_exit_ = r.exit_code;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static std::string event_file() {
    const auto files = list_event_files(dir_ + "/run/tb/train");
    return files.size() == 1 ? files[0] : "";
  }
  static std::string dir_, train_output_;
  static int train_exit_;
};
std::string TensorBoardCli::dir_, TensorBoardCli::train_output_;
int TensorBoardCli::train_exit_ = -1;

TEST_F(TensorBoardCli, TrainWritesTheExpectedTagsAtMonotoneSteps) {
  ASSERT_EQ(train_exit_, 0) << train_output_;
  const std::string file = event_file();
  ASSERT_FALSE(file.empty()) << "expected one event file in " << dir_ << "/run/tb/train";
  const EventFileContents c = read_event_file(file);
  EXPECT_EQ(c.status, tfrecord::ScanStatus::kComplete) << c.problem;
  EXPECT_EQ(c.file_version, "brain.Event:2");
  EXPECT_EQ(c.records, 1 + 3);  // file_version, then one event per metrics.csv row
  std::map<std::string, std::vector<int64_t>> steps;
  for (const ScalarPoint& p : c.scalars) steps[p.tag].push_back(p.step);
  for (const char* tag : {"train/return", "train/coverage", "train/distance",
                          "train/agent0/critic_loss", "train/agent0/actor_loss",
                          "explore/global_raw", "explore/global_norm", "explore/gcam_entropy",
                          "system/env_steps_per_s", "system/updates_per_s", "system/replay_size"}) {
    ASSERT_TRUE(steps.count(tag)) << tag;
    const std::vector<int64_t>& s = steps[tag];
    EXPECT_EQ(s.size(), 3u) << tag;
    for (size_t i = 1; i < s.size(); ++i) EXPECT_GT(s[i], s[i - 1]) << tag;
  }
  for (const auto& [tag, s] : steps) {
    EXPECT_TRUE(tag.rfind("train/", 0) == 0 || tag.rfind("explore/", 0) == 0 ||
                tag.rfind("system/", 0) == 0)
        << tag;
    EXPECT_EQ(tag.find("intrinsic/"), std::string::npos) << tag;
  }
  // The step is env steps: sparse_spread's 25 steps x envs per episode, 10 episodes a row.
  EXPECT_GT(steps["train/return"].front(), 0);
}

TEST_F(TensorBoardCli, TbDumpPrintsStepTagValueLines) {
  ASSERT_EQ(train_exit_, 0) << train_output_;
  const std::string file = event_file();
  ASSERT_FALSE(file.empty());
  const auto r = run_cimarl("tb-dump " + file);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const EventFileContents c = read_event_file(file);
  std::istringstream lines(r.output);
  std::string line;
  size_t n = 0;
  std::set<std::string> tags;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    long long step = -1;
    std::string tag;
    double value = 0;
    ASSERT_TRUE(static_cast<bool>(fields >> step >> tag >> value)) << line;
    ASSERT_LT(n, c.scalars.size());
    EXPECT_EQ(step, c.scalars[n].step);
    EXPECT_EQ(tag, c.scalars[n].tag);
    tags.insert(tag);
    ++n;
  }
  EXPECT_EQ(n, c.scalars.size());
  EXPECT_TRUE(tags.count("train/return"));
  EXPECT_TRUE(tags.count("train/coverage"));
}

TEST_F(TensorBoardCli, TbDumpJson) {
  ASSERT_EQ(train_exit_, 0) << train_output_;
  const auto r = run_cimarl("tb-dump --json " + event_file());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["file_version"], "brain.Event:2");
  EXPECT_EQ(j["status"], "complete");
  ASSERT_FALSE(j["scalars"].empty());
  EXPECT_EQ(j["scalars"][0]["tag"], "train/return");
}

TEST_F(TensorBoardCli, TbDumpReportsTruncationAndCorruption) {
  ASSERT_EQ(train_exit_, 0) << train_output_;
  const std::string bytes = read_file(event_file());
  const std::string truncated = dir_ + "/truncated.tfevents";
  write_file_atomic(truncated, bytes.substr(0, bytes.size() - 5));
  auto r = run_cimarl("tb-dump " + truncated);
  EXPECT_EQ(r.exit_code, 0) << r.output;  // a crash's tail: reported, not an error
  EXPECT_NE(r.output.find("truncated payload"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("stopped after 3 complete records"), std::string::npos) << r.output;

  std::string bad = bytes;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 0x40);
  const std::string corrupt = dir_ + "/corrupt.tfevents";
  write_file_atomic(corrupt, bad);
  r = run_cimarl("tb-dump " + corrupt);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("corrupt record"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("CRC mismatch"), std::string::npos) << r.output;

  r = run_cimarl("tb-dump --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("step tag value"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace cimarl
