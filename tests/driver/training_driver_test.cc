// The TrainingDriver on its own (what `cimarl train` and the learner role share): its
// schedules in episodes, where a resumed run picks them up, the update round, the files.
#include "driver/training_driver.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "learner/checkpoint.h"

namespace cimarl {
namespace {

std::string temp_run(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_driver_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

config::ExperimentConfig small() {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(8);
  cfg.mutable_train()->set_updates_per_round(2);
  cfg.mutable_train()->set_log_every_episodes(10);
  cfg.mutable_train()->set_checkpoint_every_episodes(25);
  cfg.mutable_network()->set_hidden(16);
  return cfg;
}

const TransitionLayout kLayout{3, 18, 5};  // simple_spread
const std::vector<std::string> kMetrics{"coverage", "distance"};

TEST(TrainingDriver, SchedulesComeDueAtTheirMultiplesOnce) {
  TrainingDriver d(small(), kLayout, kMetrics, 25, {});
  EXPECT_FALSE(d.take_log_due(9));
  EXPECT_TRUE(d.take_log_due(10));
  EXPECT_FALSE(d.take_log_due(10));
  EXPECT_TRUE(d.take_log_due(34));  // past 20 and 30 in one step: one line, next at 40
  EXPECT_FALSE(d.take_log_due(39));
  EXPECT_TRUE(d.take_log_due(40));
  EXPECT_FALSE(d.take_checkpoint_due(24));
  EXPECT_TRUE(d.take_checkpoint_due(25));
  EXPECT_FALSE(d.take_checkpoint_due(49));
  EXPECT_TRUE(d.take_checkpoint_due(80));
  EXPECT_FALSE(d.take_checkpoint_due(99));
  EXPECT_TRUE(d.take_checkpoint_due(100));
}

TEST(TrainingDriver, WarmupIsTheRateLimitersFromTheConfig) {
  TrainingDriver d(small(), kLayout, kMetrics, 25, {});
  EXPECT_EQ(d.rate_limiter().warmup(), 8 * 25);  // batch_size x episode length
  // The algorithm's batches (one per agent for MADDPG) times updates_per_round.
  EXPECT_EQ(d.rate_limiter().batches_per_round(), 3 * 2);
}

TEST(TrainingDriver, UpdateRoundDoesTheConfiguredUpdatesOnTheGivenBatches) {
  TrainingDriver d(small(), kLayout, kMetrics, 25, {});
  const int nb = d.algorithm().batches_per_round();
  std::vector<std::vector<float>> batches(
      nb, std::vector<float>(static_cast<size_t>(8) * kLayout.row_width(), 0.1f));
  std::vector<const float*> ptrs;
  ptrs.reserve(batches.size());
  for (const auto& b : batches) ptrs.push_back(b.data());
  std::vector<int> asked;
  d.update_round([&](int u) {
    asked.push_back(u);
    return ptrs.data();
  });
  EXPECT_EQ(asked, (std::vector<int>{0, 1}));
  EXPECT_EQ(d.algorithm().updates(), 2);
}

TEST(TrainingDriver, ResumedSchedulesStartAfterTheCheckpointsEpisodes) {
  const std::string dir = temp_run("resume");
  proto::Checkpoint ckpt;
  {
    TrainingDriver first(small(), kLayout, kMetrics, 25, {dir, "train", {}});
    ckpt = first.checkpoint(57, 1425);
  }
  EXPECT_EQ(ckpt.episodes(), 57);
  EXPECT_EQ(ckpt.env_steps(), 1425);
  EXPECT_EQ(ckpt.algorithm(), "maddpg");
  EXPECT_EQ(ckpt.scenario(), "simple_spread");
  TrainingDriver resumed(small(), kLayout, kMetrics, 25, {dir, "train", {}});
  resumed.resume(ckpt);
  EXPECT_FALSE(resumed.take_log_due(59));
  EXPECT_TRUE(resumed.take_log_due(60));
  EXPECT_FALSE(resumed.take_checkpoint_due(74));
  EXPECT_TRUE(resumed.take_checkpoint_due(75));
}

TEST(TrainingDriver, KeepsTheNewestCheckpointsUpToTheOneWritten) {
  const std::string dir = temp_run("prune");
  TrainingDriver d(small(), kLayout, kMetrics, 25, {dir, "train", {}});
  for (const int64_t e : {25, 50, 75, 100, 125}) d.save_checkpoint(d.checkpoint(e, e * 25));
  std::vector<int64_t> steps;
  for (const std::string& p : list_checkpoints(dir)) steps.push_back(checkpoint_step(p));
  EXPECT_EQ(steps, (std::vector<int64_t>{75, 100, 125}));
  // A checkpoint of an earlier count (a run resumed from an older one): later ones go.
  d.save_checkpoint(d.checkpoint(80, 2000));
  steps.clear();
  for (const std::string& p : list_checkpoints(dir)) steps.push_back(checkpoint_step(p));
  EXPECT_EQ(steps, (std::vector<int64_t>{75, 80}));
  std::filesystem::remove_all(dir);
}

TEST(TrainingDriver, CsvLinesCarryTheSummaryAndTheAlgorithmsColumns) {
  const std::string dir = temp_run("csv");
  std::filesystem::create_directories(dir);
  {
    TrainingDriver d(small(), kLayout, kMetrics, 25, {dir, "learner", {}});
    d.open_files();
    d.log(EpisodeSummary{10, 250, 0, 1.5, -3.25, {1.5, 0.75}});
    d.close_tensorboard();
  }
  std::ifstream in(dir + "/metrics.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header.rfind("episode,env_steps,updates,wall_s,return,coverage,distance,", 0), 0u)
      << header;
  EXPECT_EQ(row.rfind("10,250,0,", 0), 0u) << row;
  EXPECT_NE(row.find(",-3.25,1.5,0.75"), std::string::npos) << row;
  EXPECT_TRUE(std::filesystem::is_directory(dir + "/tb/learner"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
