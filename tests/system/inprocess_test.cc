// Every role in one process on one domain (Cyclone delivers locally): a short training run
// where the counts of transitions published, stored and sampled agree, weights reach the
// worker, and the policy learns; and the rows a worker writes arrive in replay's ring and in
// the learner's batches byte for byte (one transition layout on every hop).
#include <atomic>
#include <chrono>
#include <cstring>
#include <string>
#include <unordered_set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/endpoint.h"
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

// The worker's rows (common/transition.h) are what the wire carries, what replay's ring holds
// and what the learner's updates read: compared with memcmp, row for row, while the ring wraps
// and messages end between env steps. *out: the rows published.
void rows_arrive_bit_identical(const std::string& scenario, int domain_key,
                               std::vector<float>* out) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario(scenario);
  cfg.mutable_rollout()->set_envs(8);
  cfg.mutable_train()->set_batch_size(32);
  cfg.mutable_train()->set_warmup_transitions(300);
  cfg.mutable_train()->set_replay_capacity(1000);      // wraps twice below
  cfg.mutable_dds()->set_transitions_per_message(50);  // not a multiple of the 8 rows a step
  cfg.mutable_dds()->set_run_id(test_run_id("rows_" + scenario));
  cfg.mutable_dds()->set_status_period_ms(20);
  const ServiceContext ctx = make_service_context(cfg);
  const size_t width = static_cast<size_t>(ctx.layout.row_width());
  dds::ParticipantOptions po;
  po.domain_id = test_domain(domain_key);
  po.max_participants = 8;
  dds::Participant participant(po);
  // What the worker writes, as it is on the wire (a second reader of its transitions).
  dds::Reader<cimarl_msg_TransitionBatch> wire(participant);
  ReplayService replay(ctx, participant, {});
  LearnerService learner(ctx, participant, {});
  RolloutService worker(ctx, participant, {});
  std::vector<float> published;
  auto take_wire = [&] {
    wire.take([&](const cimarl_msg_TransitionBatch& m) {
      ASSERT_EQ(m.transitions.rows._length, m.transitions.count * width);
      published.insert(published.end(), m.transitions.rows._buffer,
                       m.transitions.rows._buffer + m.transitions.rows._length);
    });
  };

  std::atomic<bool> never{false};
  const double deadline = now_s() + 120;  // a few seconds on an idle machine
  while (total_matched_writers(wire) == 0 && now_s() < deadline) {
    worker.poll(std::chrono::milliseconds(1), never);
  }
  ASSERT_GT(total_matched_writers(wire), 0u);
  learner.publish_weights();
  constexpr int64_t kStored = 2500;
  double last_status = 0;
  while ((replay.buffer().total_added() < kStored || learner.counters().batches_received < 20) &&
         now_s() < deadline) {
    worker.poll(std::chrono::nanoseconds(0), never);
    take_wire();
    replay.poll(std::chrono::nanoseconds(0));
    learner.poll(std::chrono::nanoseconds(0));
    if (now_s() - last_status > 0.02) {
      replay.publish_status();
      learner.publish_status();
      last_status = now_s();
    }
  }
  // The worker stops; what it wrote is taken by both readers.
  const uint64_t sent = worker.counters().transitions_published;
  while ((replay.counters().transitions_stored < sent || published.size() < sent * width) &&
         now_s() < deadline) {
    take_wire();
    replay.poll(std::chrono::milliseconds(1));
  }
  ASSERT_GE(replay.buffer().total_added(), kStored) << "did not finish in time";
  ASSERT_GE(learner.counters().batches_received, 20u);
  ASSERT_EQ(published.size(), sent * width);
  const ReplayBuffer& ring = replay.buffer();
  ASSERT_EQ(static_cast<uint64_t>(ring.total_added()), sent);
  ASSERT_EQ(ring.size(), ring.capacity());
  EXPECT_EQ(replay.counters().transition_gaps, 0u);

  // The ring: transition t (in the order written) at t % capacity, the last `capacity` of them.
  int64_t differing = 0;
  for (int64_t t = ring.total_added() - ring.capacity(); t < ring.total_added(); ++t) {
    if (std::memcmp(ring.row(t % ring.capacity()), published.data() + t * width,
                    width * sizeof(float)) != 0) {
      ++differing;
    }
  }
  EXPECT_EQ(differing, 0) << "of " << ring.capacity() << " rows in the ring";

  // The learner's latest batch: every row one the worker wrote, bytes unchanged.
  std::unordered_set<std::string> rows_written;
  for (uint64_t t = 0; t < sent; ++t) {
    rows_written.emplace(reinterpret_cast<const char*>(published.data() + t * width),
                         width * sizeof(float));
  }
  const float* batch = learner.latest_batch();
  ASSERT_NE(batch, nullptr);
  int unknown = 0;
  for (int i = 0; i < cfg.train().batch_size(); ++i) {
    const std::string row(reinterpret_cast<const char*>(batch + i * width), width * sizeof(float));
    unknown += rows_written.count(row) == 0 ? 1 : 0;
  }
  EXPECT_EQ(unknown, 0) << "of " << cfg.train().batch_size() << " rows in the learner's batch";
  // Not trivially equal: the rows differ from each other.
  EXPECT_GT(rows_written.size(), static_cast<size_t>(sent / 2));
  *out = std::move(published);
}

TEST(SystemInProcess, TransitionRowsArriveBitIdenticalInReplayAndLearner) {
  std::vector<float> rows;
  rows_arrive_bit_identical("simple_spread", 7, &rows);
}

// The same path for rows with per-agent episode ends: the robots' done and frozen flags are
// among the rows that arrive bit-identical.
TEST(SystemInProcess, TurtleBot3RowsWithAgentEndsArriveBitIdentical) {
  std::vector<float> rows;
  rows_arrive_bit_identical("turtlebot3_nav", 30, &rows);
  ASSERT_FALSE(rows.empty());
  config::ExperimentConfig cfg;
  cfg.set_scenario("turtlebot3_nav");
  const sim::EnvSpec spec = sim::scenario_spec(cfg);
  const TransitionLayout l{spec.n_agents, spec.obs_dim, spec.act_dim};
  size_t done = 0, frozen = 0;
  for (size_t t = 0; t < rows.size() / l.row_width(); ++t) {
    for (int j = 0; j < l.n_agents; ++j) {
      done += rows[t * l.row_width() + l.done_offset(j)] == 1.0f;
      frozen += rows[t * l.row_width() + l.frozen_offset(j)] == 1.0f;
    }
  }
  EXPECT_GT(done, 0u);
  EXPECT_GT(frozen, 0u);
}

}  // namespace
}  // namespace cimarl
