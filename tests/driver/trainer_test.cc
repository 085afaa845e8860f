#include "driver/trainer.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "learner/checkpoint.h"
#include "learner/evaluate.h"

namespace cimarl {
namespace {

std::string temp_run(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

config::ExperimentConfig quick(const std::string& algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(128);
  cfg.mutable_train()->set_warmup_transitions(500);
  cfg.mutable_train()->set_checkpoint_every_episodes(20);
  cfg.mutable_train()->set_log_every_episodes(10);
  cfg.mutable_curiosity()->set_enabled(algorithm == "cimaddpg");
  return cfg;
}

TrainerOptions files_in(const std::string& dir) {
  TrainerOptions o;
  o.run_dir = dir;
  o.progress = false;
  return o;
}

TEST(Trainer, WritesCsvCheckpointsAndSnapshot) {
  const std::string dir = temp_run("trainer_files");
  Trainer t(quick("cimaddpg"), files_in(dir));
  t.run(60);
  EXPECT_EQ(t.episodes(), 60);
  EXPECT_EQ(t.env_steps(), 60 * 25);
  // (1500 - 500 warm-up) / 100 steps per update, counting the round at step 500.
  EXPECT_EQ(t.algorithm().updates(), 11);
  EXPECT_TRUE(std::filesystem::exists(dir + "/config.pbtxt"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/replay.snapshot"));
  const auto ckpts = list_checkpoints(dir);
  ASSERT_EQ(ckpts.size(), 3u);  // 20, 40 and the final 60
  EXPECT_EQ(ckpts.back(), checkpoint_path(dir, 60));
  std::ifstream csv(dir + "/metrics.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("episode,env_steps,updates,wall_s,return,coverage,distance,", 0), 0u);
  EXPECT_NE(header.find("intrinsic/agent2_weight"), std::string::npos);
  EXPECT_NE(header.find("intrinsic/global_raw"), std::string::npos);
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 6);
  std::filesystem::remove_all(dir);
}

// The second periodic schedule (train.eval2_*) adds its own eval2/* columns after the
// algorithm's; a particle run without it writes the columns it always did (no eval column).
TEST(Trainer, SecondPeriodicEvaluationColumnsOnlyWhenAskedFor) {
  auto header_of = [](const config::ExperimentConfig& cfg, const std::string& name) {
    const std::string dir = temp_run(name);
    Trainer t(cfg, files_in(dir));
    t.run(40);
    std::ifstream csv(dir + "/metrics.csv");
    std::string header;
    std::getline(csv, header);
    std::vector<std::string> rows;
    for (std::string line; std::getline(csv, line);) rows.push_back(line);
    std::filesystem::remove_all(dir);
    return std::make_pair(header, rows);
  };
  const auto [plain, plain_rows] = header_of(quick("maddpg"), "trainer_no_eval2");
  EXPECT_EQ(plain.rfind("episode,env_steps,updates,wall_s,return,coverage,distance,", 0), 0u);
  EXPECT_EQ(plain.find("eval"), std::string::npos) << plain;

  auto cfg = quick("maddpg");
  cfg.mutable_train()->set_eval2_every_episodes(20);
  cfg.mutable_train()->set_eval2_episodes(5);
  cfg.mutable_train()->set_eval2_seed(77);
  const auto [with, rows] = header_of(cfg, "trainer_eval2");
  // The same columns, then the schedule's.
  EXPECT_EQ(with, plain + ",eval2/episode,eval2/coverage,eval2/distance,eval2/return");
  ASSERT_EQ(rows.size(), 4u);                        // episodes 10, 20, 30, 40
  auto eval2_episode = [](const std::string& row) {  // 4th cell from the end
    size_t at = row.size();
    for (int k = 0; k < 4; ++k) at = row.find_last_of(',', at - 1);
    return std::stod(row.substr(at + 1));
  };
  EXPECT_EQ(eval2_episode(rows[0]), 0.0);  // none yet
  EXPECT_EQ(eval2_episode(rows[1]), 20.0);
  EXPECT_EQ(eval2_episode(rows[2]), 20.0);  // the last one made
  EXPECT_EQ(eval2_episode(rows[3]), 40.0);
}

TEST(Trainer, SameSeedSameRunDifferentSeedDifferentRun) {
  TrainerOptions no_files;
  no_files.progress = false;
  no_files.write_files = false;
  auto cfg = quick("maddpg");
  Trainer a(cfg, no_files), b(cfg, no_files);
  a.run(40);
  b.run(40);
  EXPECT_EQ(a.algorithm().policy().block(), b.algorithm().policy().block());
  cfg.set_seed(2);
  Trainer c(cfg, no_files);
  c.run(40);
  EXPECT_NE(a.algorithm().policy().block(), c.algorithm().policy().block());
}

TEST(Trainer, ResumeGivesTheSameNextUpdateAsAnUninterruptedRun) {
  for (const std::string algorithm : {"maddpg", "cimaddpg"}) {
    SCOPED_TRACE(algorithm);
    const std::string dir = temp_run("trainer_resume_" + algorithm);
    const auto cfg = quick(algorithm);
    int64_t updates_at_stop = 0;
    {
      Trainer first(cfg, files_in(dir));
      first.run(40);
      updates_at_stop = first.algorithm().updates();
    }
    std::string used;
    const proto::Checkpoint ckpt = read_latest_checkpoint(dir, &used);
    EXPECT_EQ(ckpt.episodes(), 40);
    EXPECT_EQ(ckpt.learner().updates(), updates_at_stop);
    Trainer resumed(ckpt, cfg, files_in(dir));
    EXPECT_EQ(resumed.replay().size(), 40 * 25);
    resumed.run_until_updates(updates_at_stop + 3);

    TrainerOptions no_files;
    no_files.progress = false;
    no_files.write_files = false;
    Trainer straight(cfg, no_files);
    straight.run_until_updates(updates_at_stop + 3);
    EXPECT_EQ(resumed.env_steps(), straight.env_steps());
    EXPECT_EQ(resumed.algorithm().policy().block(), straight.algorithm().policy().block());
    std::filesystem::remove_all(dir);
  }
}

// MADDPG with the shared defaults (batch 1024, lr 0.01, ...) on simple_spread: after a
// short run the greedy policy is clearly better than the untrained one.
TEST(Trainer, MaddpgLearnsOnSimpleSpread) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_threads(2);
  TrainerOptions no_files;
  no_files.progress = false;
  no_files.write_files = false;
  Trainer t(cfg, no_files);
  const EvalResult before = evaluate(cfg, t.algorithm().policy().block(), 200, 7);
  t.run(4000);
  const EvalResult after = evaluate(cfg, t.algorithm().policy().block(), 200, 7);
  EXPECT_LT(after.distance_mean, 0.75 * before.distance_mean)
      << "before " << before.distance_mean << " after " << after.distance_mean;
  EXPECT_GT(after.return_mean, before.return_mean + 20)
      << "before " << before.return_mean << " after " << after.return_mean;
}

}  // namespace
}  // namespace cimarl
