// The distributed roles on turtlebot3_nav in one process on one domain (loopback): episodes
// of the DART world end on different steps per env, transitions flow worker -> replay ->
// learner, update rounds happen, and the learner evaluates its policy every
// train.eval_every_episodes episodes into metrics.csv as `cimarl train` does. What arrives
// says what happened: every row replay stored has a robot's +10 or -10 on the step its
// done flag rises and only then, frozen robots done and silent, terminal exactly when all
// are done; every evaluation's return is 10 (success - collision) over counts of its
// 2 episodes x 3 robots, its steps to goal within what its successes allow.
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/participant.h"
#include "distributed/learner_service.h"
#include "distributed/replay_service.h"
#include "distributed/rollout_service.h"
#include "replay/replay_buffer.h"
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

  // The rows replay holds, as the world made them (sim/turtlebot3/nav_env.cc): a robot is
  // paid +10 (goal) or -10 (collision) on the step it stops and never else; once stopped it
  // is frozen (done, unpaid) for the rest of the episode; terminal when all three stopped.
  const ReplayBuffer& ring = replay.buffer();
  const TransitionLayout& lay = ring.layout();
  ASSERT_EQ(lay.n_agents, 3);
  ASSERT_EQ(ring.size(), static_cast<int64_t>(r.transitions_stored));
  std::vector<uint64_t> ends(lay.n_agents, 0);
  for (int64_t k = 0; k < ring.size(); ++k) {
    const float* row = ring.row(k);
    bool all_done = true;
    for (int i = 0; i < lay.n_agents; ++i) {
      const float reward = row[lay.reward_offset(i)], done = row[lay.done_offset(i)];
      const float frozen = row[lay.frozen_offset(i)];
      SCOPED_TRACE("row " + std::to_string(k) + ", robot " + std::to_string(i));
      ASSERT_TRUE(reward == 0.0f || reward == 10.0f || reward == -10.0f) << reward;
      ASSERT_TRUE(done == 0.0f || done == 1.0f) << done;
      ASSERT_TRUE(frozen == 0.0f || frozen == 1.0f) << frozen;
      const bool ended_now = done == 1.0f && frozen == 0.0f;
      ASSERT_EQ(reward != 0.0f, ended_now) << "reward " << reward << ", done " << done;
      if (frozen == 1.0f) {
        ASSERT_EQ(done, 1.0f);
      }
      ends[i] += ended_now ? 1 : 0;
      all_done = all_done && done == 1.0f;
    }
    ASSERT_EQ(row[lay.terminal_offset()], all_done ? 1.0f : 0.0f) << "row " << k;
  }
  for (int i = 0; i < lay.n_agents; ++i) {  // at most one end per robot and episode
    EXPECT_LE(ends[i], w.episodes + static_cast<uint64_t>(cfg.rollout().envs())) << i;
  }
  // Exploring robots end about 4 in 10 of their episodes (14 of 36 in one run): none at all
  // would mean the checks above saw no end to check.
  EXPECT_GT(ends[0] + ends[1] + ends[2], 0u);

  // metrics.csv: eval/* columns, and the learner's evaluations at 4, 8 ... episodes; eval2/*
  // at 5, 10 ...
  std::ifstream csv(dir + "/metrics.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const auto header = split_csv(line);
  int at = -1, success = -1, collision = -1, steps = -1, ret = -1, at2 = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "eval/episode") at = static_cast<int>(i);
    if (header[i] == "eval2/episode") at2 = static_cast<int>(i);
    if (header[i] == "eval/success_rate") success = static_cast<int>(i);
    if (header[i] == "eval/collision_rate") collision = static_cast<int>(i);
    if (header[i] == "eval/steps_to_goal") steps = static_cast<int>(i);
    if (header[i] == "eval/return") ret = static_cast<int>(i);
  }
  ASSERT_GE(at, 0) << line;
  ASSERT_GE(success, 0) << line;
  ASSERT_GE(collision, 0) << line;
  ASSERT_GE(steps, 0) << line;
  ASSERT_GE(ret, 0) << line;
  ASSERT_GE(at2, 0) << line;
  // An evaluation covers 2 episodes x 3 robots: rates are counts of 6 (the CSV's %.6g).
  const double robots = 2.0 * 3;
  const auto count_of = [&](double rate) {
    const double count = rate * robots;
    EXPECT_NEAR(count, std::round(count), 1e-4) << rate << " is no count of " << robots;
    return std::round(count);
  };
  double last_eval = 0, last_eval2 = 0;
  int evaluations = 0;
  while (std::getline(csv, line)) {
    const auto row = split_csv(line);
    last_eval = std::stod(row[at]);
    last_eval2 = std::stod(row[at2]);
    if (last_eval == 0) continue;  // no evaluation yet
    ++evaluations;
    SCOPED_TRACE(line);
    const double s = std::stod(row[success]), c = std::stod(row[collision]);
    const double reached = count_of(s), collided = count_of(c);
    EXPECT_LE(reached + collided, robots);
    // Return per robot and episode: +10 per goal, -10 per collision, nothing else.
    EXPECT_NEAR(std::stod(row[ret]), 10.0 * (reached - collided) / robots, 1e-4);
    // Steps to goal: 500 for a robot that never arrived, at least 1 for one that did.
    const double to_goal = std::stod(row[steps]);
    EXPECT_LE(to_goal, 500.0 + 1e-3);
    EXPECT_GE(to_goal, (500.0 * (robots - reached) + reached) / robots - 1e-3);
  }
  EXPECT_GE(evaluations, 1);
  EXPECT_GE(last_eval, 4.0);
  EXPECT_GE(last_eval2, 5.0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
