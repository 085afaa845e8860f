// Trainer on envs that end their episodes on different steps and report metrics of their
// own names: logging, checkpoints and the stop follow episode counts, the metrics CSV is
// named by the scenario, resume restores each env's count, and a config naming a metric
// the scenario does not report is refused.
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "driver/trainer.h"
#include "learner/checkpoint.h"
#include "tests/support/varied_length_env.h"

namespace cimarl {
namespace {

using testing::VariedLengthEnv;

constexpr int kEnvs = 4, kLogEvery = 5, kCheckpointEvery = 10;

std::string temp_run(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

config::ExperimentConfig varied_config() {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario(VariedLengthEnv::test_spec().scenario);
  cfg.mutable_rollout()->set_envs(kEnvs);
  cfg.mutable_network()->set_hidden(16);
  cfg.mutable_network()->set_layers(1);
  cfg.mutable_train()->set_batch_size(32);
  cfg.mutable_train()->set_warmup_transitions(64);
  cfg.mutable_train()->set_steps_per_update(20);
  cfg.mutable_train()->set_log_every_episodes(kLogEvery);
  cfg.mutable_train()->set_checkpoint_every_episodes(kCheckpointEvery);
  return cfg;
}

TrainerOptions options_in(const std::string& dir) {
  TrainerOptions o;
  o.run_dir = dir;
  o.progress = false;
  o.make_env = testing::varied_length_envs();
  return o;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

TEST(TrainerEpisodes, LogsAndCheckpointsOnEpisodeCounts) {
  const std::string dir = temp_run("trainer_varied");
  Trainer t(varied_config(), options_in(dir));
  t.run(37);
  // Episodes end one env at a time: the run stops in the first step that reaches 37.
  EXPECT_GE(t.episodes(), 37);
  EXPECT_LT(t.episodes(), 37 + kEnvs);
  const auto& counts = t.worker().env_episodes();
  EXPECT_EQ(std::accumulate(counts.begin(), counts.end(), int64_t{0}), t.episodes());

  std::ifstream csv(dir + "/metrics.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("episode,env_steps,updates,wall_s,return,success_rate,collision_rate,"
                         "steps_to_goal,",
                         0),
            0u)
      << header;
  EXPECT_EQ(header.find("coverage"), std::string::npos);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) rows.push_back(split(line));
  ASSERT_GE(rows.size(), 7u);  // 5, 10, ..., 35 and the final row
  int64_t threshold = kLogEvery;
  for (size_t k = 0; k + 1 < rows.size(); ++k) {
    SCOPED_TRACE(k);
    const int64_t episodes = std::stoll(rows[k][0]);
    // Written in the step that first reaches the next multiple (a step ends < kEnvs more).
    EXPECT_GE(episodes, threshold);
    EXPECT_LT(episodes, threshold + kEnvs);
    while (threshold <= episodes) threshold += kLogEvery;
    const double success = std::stod(rows[k][5]), steps_to_goal = std::stod(rows[k][7]);
    EXPECT_GE(success, 0.0);
    EXPECT_LE(success, 1.0);
    EXPECT_GE(steps_to_goal, VariedLengthEnv::kMinLength);
    EXPECT_LE(steps_to_goal, VariedLengthEnv::kMaxLength);
  }
  EXPECT_EQ(std::stoll(rows.back()[0]), t.episodes());

  // Checkpoints in the step reaching each multiple of 10, some envs mid-episode; the last
  // three are kept (about 20, 30 and the final one).
  const auto ckpts = list_checkpoints(dir);
  ASSERT_EQ(ckpts.size(), 3u);
  EXPECT_EQ(ckpts.back(), checkpoint_path(dir, t.episodes()));
  for (size_t k = 0; k < ckpts.size(); ++k) {
    SCOPED_TRACE(ckpts[k]);
    const proto::Checkpoint c = read_checkpoint(ckpts[k]);
    if (k + 1 < ckpts.size()) {
      const int64_t multiple = (k + 2) * kCheckpointEvery;
      EXPECT_GE(c.episodes(), multiple);
      EXPECT_LT(c.episodes(), multiple + kEnvs);
    }
    ASSERT_EQ(c.env_episodes_size(), kEnvs);
    EXPECT_EQ(std::accumulate(c.env_episodes().begin(), c.env_episodes().end(), int64_t{0}),
              c.episodes());
    EXPECT_EQ(c.env_rng_size(), 4 * kEnvs);
  }
  std::filesystem::remove_all(dir);
}

TEST(TrainerEpisodes, StopsAndSavesInTheFirstStepThatEndsAnEpisode) {
  const std::string dir = temp_run("trainer_varied_stop");
  std::atomic<bool> stop{true};  // as if Ctrl-C came before the first step
  TrainerOptions o = options_in(dir);
  o.stop = &stop;
  Trainer t(varied_config(), o);
  t.run(1000);
  EXPECT_GE(t.episodes(), 1);
  EXPECT_LE(t.episodes(), kEnvs);
  EXPECT_LE(t.env_steps(), kEnvs * VariedLengthEnv::kMaxLength);
  EXPECT_TRUE(std::filesystem::exists(checkpoint_path(dir, t.episodes())));
  EXPECT_TRUE(std::filesystem::exists(dir + "/replay.snapshot"));
  std::filesystem::remove_all(dir);
}

TEST(TrainerEpisodes, ResumeRestoresEachEnvsEpisodesAndAppendsToTheCsv) {
  const std::string dir = temp_run("trainer_varied_resume");
  const auto cfg = varied_config();
  std::vector<int64_t> counts;
  {
    Trainer first(cfg, options_in(dir));
    first.run(23);
    counts = first.worker().env_episodes();
  }
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(dir, &used);
  EXPECT_EQ(std::vector<int64_t>(ckpt.env_episodes().begin(), ckpt.env_episodes().end()), counts);
  Trainer resumed(ckpt, cfg, options_in(dir));
  EXPECT_EQ(resumed.episodes(), ckpt.episodes());
  EXPECT_EQ(resumed.worker().env_episodes(), counts);
  resumed.run(45);
  EXPECT_GE(resumed.episodes(), 45);
  const auto& after = resumed.worker().env_episodes();
  EXPECT_EQ(std::accumulate(after.begin(), after.end(), int64_t{0}), resumed.episodes());
  std::ifstream csv(dir + "/metrics.csv");
  std::string line;
  int headers = 0;
  while (std::getline(csv, line)) headers += line.rfind("episode,", 0) == 0 ? 1 : 0;
  EXPECT_EQ(headers, 1);
  std::filesystem::remove_all(dir);
}

TEST(TrainerEpisodes, ProgressMetricMustBeOneTheScenarioReports) {
  auto cfg = varied_config();
  cfg.mutable_train()->set_progress_metric("steps_to_goal");
  TrainerOptions o = options_in("");
  o.write_files = false;
  EXPECT_NO_THROW(Trainer(cfg, o));
  cfg.mutable_train()->set_progress_metric("coverage");
  try {
    Trainer t(cfg, o);
    FAIL() << "a metric the scenario does not report was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("field train.progress_metric = 'coverage'"), std::string::npos) << what;
    EXPECT_NE(what.find("success_rate, collision_rate, steps_to_goal"), std::string::npos) << what;
  }
  // The CLI's check of a particle config names the config file, field and value.
  config::ExperimentConfig particle;
  particle.set_scenario("simple_spread");
  particle.mutable_train()->set_progress_metric("distance");
  EXPECT_NO_THROW(sim::check_env(particle, "configs/x.pbtxt"));
  particle.mutable_train()->set_progress_metric("success_rate");
  try {
    sim::check_env(particle, "configs/x.pbtxt");
    FAIL() << "unknown metric accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "configs/x.pbtxt: field train.progress_metric = 'success_rate': scenario "
                  "'simple_spread' reports no such metric (it reports: coverage, distance)"),
              std::string::npos)
        << e.what();
  }
}

// The paper's protocol during training: every eval_every_episodes episodes the current
// policy is evaluated over eval_during_episodes episodes; the CSV carries the last result.
TEST(TrainerEpisodes, PeriodicEvaluationGoesIntoTheMetricsCsv) {
  const std::string dir = temp_run("trainer_periodic_eval");
  auto cfg = varied_config();
  cfg.mutable_train()->set_eval_every_episodes(10);
  cfg.mutable_train()->set_eval_during_episodes(6);
  Trainer t(cfg, options_in(dir));
  t.run(31);
  std::ifstream csv(dir + "/metrics.csv");
  std::string line;
  std::getline(csv, line);
  const auto header = split(line);
  auto column = [&](const std::string& name) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    ADD_FAILURE() << "no column " << name << " in " << line;
    return 0;
  };
  const int at = column("eval/episode"), success = column("eval/success_rate");
  column("eval/collision_rate");
  column("eval/steps_to_goal");
  column("eval/return");
  std::vector<double> eval_episodes;
  while (std::getline(csv, line)) {
    const auto row = split(line);
    eval_episodes.push_back(std::stod(row[at]));
    const double s = std::stod(row[success]);
    EXPECT_GE(s, 0.0);
    EXPECT_LE(s, 1.0);
  }
  ASSERT_FALSE(eval_episodes.empty());
  // Row by row, the evaluation shown is the last one made: 0 (none yet), then >= 10, >= 20 ...
  EXPECT_EQ(eval_episodes.front(), 0.0);
  EXPECT_GE(eval_episodes.back(), 30.0);
  for (size_t i = 1; i < eval_episodes.size(); ++i) {
    EXPECT_GE(eval_episodes[i], eval_episodes[i - 1]);
  }
}

}  // namespace
}  // namespace cimarl
