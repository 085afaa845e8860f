// The distributed roles on turtlebot3_nav in one process on one domain (loopback): episodes
// of the DART world end on different steps per env, transitions flow worker -> replay ->
// learner, update rounds happen, and the learner evaluates its policy every
// train.eval_every_episodes episodes into metrics.csv as `cimarl train` does.
#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/participant.h"
#include "distributed/learner_service.h"
#include "distributed/replay_service.h"
#include "distributed/rollout_service.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using system_testing::temp_dir;
using system_testing::test_domain;
using system_testing::test_run_id;

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

TEST(SystemInProcess, TurtleBot3TransitionsFlowUpdatesHappenAndTheLearnerEvaluates) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("cimaddpg");
  cfg.set_scenario("turtlebot3_nav");
  cfg.mutable_curiosity()->set_enabled(true);
  cfg.mutable_rollout()->set_envs(2);
  cfg.mutable_network()->set_hidden(32);
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_warmup_transitions(128);
  cfg.mutable_train()->set_steps_per_update(25);
  cfg.mutable_train()->set_log_every_episodes(2);
  cfg.mutable_train()->set_eval_every_episodes(4);
  cfg.mutable_train()->set_eval_during_episodes(2);
  cfg.mutable_train()->set_eval2_every_episodes(5);  // the second schedule, eval2/*
  cfg.mutable_train()->set_eval2_episodes(1);
  cfg.mutable_dds()->set_run_id(test_run_id("inprocess-tb3"));
  cfg.mutable_dds()->set_status_period_ms(20);
  const ServiceContext ctx = make_service_context(cfg);
  ASSERT_EQ(ctx.episode_length, 500);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(3);
  po.max_participants = 8;
  dds::Participant participant(po);
  const std::string dir = temp_dir("inprocess_tb3");
  ReplayService replay(ctx, participant, {});
  LearnerServiceOptions lo;
  lo.run_dir = dir;
  LearnerService learner(ctx, participant, lo);
  RolloutService worker(ctx, participant, {});

  std::atomic<bool> never{false};
  constexpr uint64_t kEpisodes = 10;
  const auto now_s = [] { return monotonic_seconds(); };
  const double deadline = now_s() + 240;  // a few seconds idle; margin for a loaded machine
  learner.publish_weights();
  double last_status = 0;
  while ((worker.counters().episodes < kEpisodes || learner.counters().updates < 5) &&
         now_s() < deadline) {
    worker.poll(std::chrono::nanoseconds(0), never);
    replay.poll(std::chrono::nanoseconds(0));
    learner.poll(std::chrono::nanoseconds(0));
    if (now_s() - last_status > 0.02) {
      replay.publish_status();
      worker.publish_status();
      learner.publish_status();
      last_status = now_s();
    }
  }
  ASSERT_GE(worker.counters().episodes, kEpisodes) << "did not finish in time";
  ASSERT_TRUE(worker.flush(never));
  while (now_s() < deadline &&
         replay.counters().transitions_stored < worker.counters().transitions_published) {
    replay.poll(std::chrono::milliseconds(1));
    learner.poll(std::chrono::milliseconds(1));
  }
  const RolloutCounters w = worker.counters();
  const ReplayCounters r = replay.counters();
  const LearnerCounters l = learner.counters();
  EXPECT_EQ(w.transitions_published, w.env_steps);
  EXPECT_EQ(r.transitions_stored, w.transitions_published);
  EXPECT_EQ(r.transition_gaps, 0u);
  EXPECT_GE(l.updates, 5);
  EXPECT_GE(l.batches_received, static_cast<uint64_t>(l.updates) * ctx.batches_per_round);
  EXPECT_GT(w.weights_received, 1u);
  EXPECT_GT(w.policy_version, 0u);
  // Episodes of the DART world end early (goal or collision for all robots) or at 500.
  EXPECT_LT(w.env_steps, w.episodes * 500 + 2 * 500);

  // metrics.csv: eval/* columns, and the learner's evaluations at 4, 8 ... episodes; eval2/*
  // at 5, 10 ...
  std::ifstream csv(dir + "/metrics.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const auto header = split_csv(line);
  int at = -1, success = -1, at2 = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "eval/episode") at = static_cast<int>(i);
    if (header[i] == "eval2/episode") at2 = static_cast<int>(i);
    if (header[i] == "eval/success_rate") success = static_cast<int>(i);
  }
  ASSERT_GE(at, 0) << line;
  ASSERT_GE(success, 0) << line;
  ASSERT_GE(at2, 0) << line;
  double last_eval = 0, last_eval2 = 0;
  while (std::getline(csv, line)) {
    const auto row = split_csv(line);
    last_eval = std::stod(row[at]);
    last_eval2 = std::stod(row[at2]);
    EXPECT_GE(std::stod(row[success]), 0.0);
    EXPECT_LE(std::stod(row[success]), 1.0);
  }
  EXPECT_GE(last_eval, 4.0);
  EXPECT_GE(last_eval2, 5.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
