// `cimarl launch` writes TensorBoard events for the learner and each worker under
// <run>/tb/<role>/, readable to the end, with the tags of their groups at monotone steps.
#include <unistd.h>

#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/tensorboard/event_reader.h"
#include "tests/support/run_cli.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

// Every scalar of the event files in `dir`, by tag, in file order.
std::map<std::string, std::vector<ScalarPoint>> read_role(const std::string& dir) {
  std::map<std::string, std::vector<ScalarPoint>> by_tag;
  const std::vector<std::string> files = list_event_files(dir);
  EXPECT_EQ(files.size(), 1u) << dir;
  for (const std::string& f : files) {
    const EventFileContents c = read_event_file(f);
    EXPECT_EQ(c.status, tfrecord::ScanStatus::kComplete) << c.problem;
    EXPECT_EQ(c.file_version, "brain.Event:2") << f;
    for (const ScalarPoint& p : c.scalars) by_tag[p.tag].push_back(p);
  }
  return by_tag;
}

void expect_tags_at_monotone_steps(const std::map<std::string, std::vector<ScalarPoint>>& by_tag,
                                   const std::vector<std::string>& tags) {
  for (const std::string& tag : tags) {
    const auto it = by_tag.find(tag);
    ASSERT_NE(it, by_tag.end()) << tag;
    ASSERT_FALSE(it->second.empty()) << tag;
    for (size_t i = 1; i < it->second.size(); ++i) {
      EXPECT_GE(it->second[i].step, it->second[i - 1].step) << tag;
    }
  }
}

TEST(SystemLaunch, WritesTensorBoardEventsPerRole) {
  const std::string run = system_testing::temp_dir("launch_tb");
  const int domain = system_testing::test_domain(4);
  const auto r = testing::run_cimarl(
      "launch " + std::string(CIMARL_SOURCE_DIR) +
      "/configs/maddpg_simple_spread.pbtxt --workers 1 --episodes 400 --eval-episodes 10"
      " --no-progress --max-participants 8 --domain " +
      std::to_string(domain) + " --out " + run +
      " --set dds.status_period_ms=100 --set train.batch_size=64"
      " --set train.warmup_transitions=200 --set train.log_every_episodes=50");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const auto learner = read_role(run + "/tb/learner");
  expect_tags_at_monotone_steps(
      learner, {"train/return", "train/agent0/critic_loss", "system/updates_per_s",
                "system/env_steps_per_s", "system/policy_lag_p50", "system/learner_wait_fraction",
                "system/replay_size", "system/learner_drops"});
  const auto worker = read_role(run + "/tb/worker0");
  expect_tags_at_monotone_steps(worker, {"train/return", "system/env_steps_per_s",
                                         "system/transitions_published", "system/worker_drops"});
  EXPECT_GT(worker.at("system/transitions_published").back().value, 0.0f);
  EXPECT_FALSE(std::filesystem::exists(run + "/tb/replay"));
}

}  // namespace
}  // namespace cimarl
