// Every role in one process on one domain (Cyclone delivers locally): a short training run
// where the counts of transitions published, stored and sampled agree, weights reach the
// worker, and the policy learns.
#include <atomic>
#include <chrono>

#include <gtest/gtest.h>

#include "common/dds/participant.h"
#include "distributed/learner_service.h"
#include "distributed/replay_service.h"
#include "distributed/rollout_service.h"
#include "learner/evaluate.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using system_testing::test_domain;
using system_testing::test_run_id;

double now_s() { return monotonic_seconds(); }

TEST(SystemInProcess, TrainsWithCountsThatAgreeAndLearns) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_threads(2);
  cfg.mutable_dds()->set_run_id(test_run_id("inprocess"));
  cfg.mutable_dds()->set_status_period_ms(20);
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(0);
  po.max_participants = 8;
  dds::Participant participant(po);
  ReplayService replay(ctx, participant, {});
  LearnerService learner(ctx, participant, {});
  RolloutService worker(ctx, participant, {});
  const EvalResult before = evaluate(cfg, learner.algorithm().policy().block(), 200, 7);

  // One thread drives all three roles in turn: no data races on the counters read below.
  std::atomic<bool> never{false};
  constexpr uint64_t kEpisodes = 4000;
  // Bounded in time; about 30 s on an idle 2-core machine, the margin is for a loaded one.
  const double deadline = now_s() + 300;
  learner.publish_weights();
  double last_status = 0;
  while (worker.counters().episodes < kEpisodes && now_s() < deadline) {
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
  // Drain: everything published is stored, everything served is received.
  while (now_s() < deadline &&
         (replay.counters().transitions_stored < worker.counters().transitions_published ||
          learner.counters().batches_received + learner.counters().batches_ignored <
              replay.counters().batches_served)) {
    replay.poll(std::chrono::milliseconds(1));
    learner.poll(std::chrono::milliseconds(1));
  }
  const RolloutCounters w = worker.counters();
  EXPECT_EQ(w.transitions_published, w.env_steps);
  // Takes the latest weights (and steps once more: not published, not counted above).
  worker.poll(std::chrono::milliseconds(50), never);
  const RolloutCounters w_final = worker.counters();
  const ReplayCounters r = replay.counters();
  const LearnerCounters l = learner.counters();
  EXPECT_EQ(r.transitions_stored, w.transitions_published);
  EXPECT_EQ(r.transition_gaps, 0u);
  EXPECT_EQ(r.repeats, 0u);
  EXPECT_EQ(l.batches_ignored, 0u);
  EXPECT_EQ(l.batches_received, r.batches_served);
  EXPECT_EQ(r.samples_served, r.batches_served * static_cast<uint64_t>(cfg.train().batch_size()));
  // Every received batch is used by a round except those of the round not yet complete.
  const uint64_t round = static_cast<uint64_t>(ctx.batches_per_round);
  EXPECT_GE(l.batches_received, static_cast<uint64_t>(l.updates) * round);
  EXPECT_LT(l.batches_received - static_cast<uint64_t>(l.updates) * round,
            round + cfg.replay().prefetch_batches() + round);
  // The single-process schedule: a round per 100 steps after the warm-up.
  const int64_t schedule = (static_cast<int64_t>(r.transitions_stored) - ctx.warmup) / 100 + 1;
  EXPECT_LE(l.updates, schedule);
  EXPECT_GE(l.updates, schedule - 3);
  EXPECT_GT(w_final.weights_received, 1u);
  EXPECT_EQ(w_final.policy_version, l.policy_version);
  EXPECT_GT(w_final.policy_version, 0u);

  const EvalResult after = evaluate(cfg, learner.algorithm().policy().block(), 200, 7);
  EXPECT_LT(after.distance_mean, 0.75 * before.distance_mean)
      << "before " << before.distance_mean << " after " << after.distance_mean;
  EXPECT_GT(after.return_mean, before.return_mean + 20)
      << "before " << before.return_mean << " after " << after.return_mean;
}

}  // namespace
}  // namespace cimarl
