// A learner that always has a round ready (a stand-in replay answers every request at once)
// still publishes its Status on its period, with counters that advance, and checkpoints on
// its period: the heartbeat, metrics and checkpoints do not wait for the batches to run out.
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "distributed/learner_service.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using system_testing::test_domain;
using system_testing::test_run_id;

struct Heartbeat {
  int64_t timestamp_ns;
  uint64_t updates;
  double wait_fraction;
};

TEST(SystemLearner, StatusCountersAdvanceOnTheirPeriodWhileSaturated) {
  constexpr int kStatusPeriodMs = 100;
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_threads(1);
  cfg.mutable_train()->set_batch_size(512);
  cfg.mutable_dds()->set_run_id(test_run_id("saturated"));
  cfg.mutable_dds()->set_status_period_ms(kStatusPeriodMs);
  cfg.mutable_dds()->set_checkpoint_period_s(1);
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(6);
  po.max_participants = 8;
  dds::Participant participant(po);
  const std::string run = system_testing::temp_dir("saturated");

  // The stand-in replay: one valid batch, sent for every batch asked for.
  dds::Reader<cimarl_msg_SampleRequest> requests(participant);
  dds::Writer<cimarl_msg_SampleBatch> batches(participant);
  dds::Reader<cimarl_msg_Status> statuses(participant);
  const uint32_t batch = static_cast<uint32_t>(cfg.train().batch_size());
  const TransitionLayout& l = ctx.layout;
  std::vector<float> rows(static_cast<size_t>(batch) * l.row_width(), 0.0f);  // not terminal
  for (uint32_t t = 0; t < batch; ++t) {
    float* row = rows.data() + static_cast<size_t>(t) * l.row_width();
    for (int k = 0; k < l.joint_obs_dim(); ++k) {
      const float i = static_cast<float>(t * l.joint_obs_dim() + k);
      row[l.obs_offset() + k] = 0.5f * std::sin(0.1f * i);
      row[l.next_obs_offset() + k] = 0.5f * std::cos(0.1f * i);
    }
    for (int k = 0; k < l.joint_act_dim(); ++k) {
      row[l.act_offset() + k] =
          0.2f * std::sin(0.3f * static_cast<float>(t * l.joint_act_dim() + k));
    }
    for (int j = 0; j < l.n_agents; ++j) {
      row[l.reward_offset(j)] = -0.01f * ((t * l.n_agents + j) % 7);
    }
  }

  LearnerServiceOptions options;
  options.run_dir = run;
  options.resume = false;
  LearnerService learner(ctx, participant, options);
  std::atomic<bool> stop{false};
  std::thread learner_thread([&] { learner.run(stop); });

  std::vector<Heartbeat> beats;
  struct Pending {
    uint64_t request_id;
    uint32_t learner_id, left, next;
  };
  std::deque<Pending> pending;
  const double start = monotonic_seconds();
  constexpr double kSeconds = 4.0;
  while (monotonic_seconds() - start < kSeconds) {
    requests.take([&](const cimarl_msg_SampleRequest& r) {
      pending.push_back({r.request_id, r.learner_id, r.n_batches, 0});
    });
    while (!pending.empty()) {
      Pending& p = pending.front();
      cimarl_msg_SampleBatch msg{};
      msg.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
      msg.fingerprint = ctx.identity.fingerprint;
      msg.request_id = p.request_id;
      msg.learner_id = p.learner_id;
      msg.batch_index = p.next;
      msg.replay_size = 1000000;
      msg.transitions = dds::borrow_rows(ctx.layout, rows.data(), batch);
      ASSERT_TRUE(batches.write_retrying(msg, 10));
      if (++p.next == p.left) pending.pop_front();
    }
    statuses.take([&](const cimarl_msg_Status& s) {
      if (std::string(s.role) == "learner") {
        beats.push_back({s.timestamp_ns, s.updates, s.wait_fraction});
      }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  stop.store(true);
  learner_thread.join();
  const LearnerCounters c = learner.counters();

  // Saturated: rounds ran, and the learner waited for batches a small part of the time.
  ASSERT_GT(c.updates, 20);
  ASSERT_FALSE(beats.empty());
  EXPECT_LT(beats.back().wait_fraction, 0.5);
  // The heartbeats while rounds ran (from the first that counts updates): their update counts
  // never go back and grow overall, and they come at least every two status periods. The margin (90
  // %, no gap above 10 periods) is for a loaded machine; a learner that publishes only when its
  // batches run out sends none of them.
  std::vector<Heartbeat> running;
  for (const Heartbeat& b : beats) {
    if (b.updates > 0) running.push_back(b);
  }
  const size_t expected = static_cast<size_t>(kSeconds * 1000 / kStatusPeriodMs / 2);
  ASSERT_GE(running.size(), expected) << "heartbeats while saturated: " << running.size();
  size_t within_two_periods = 0;
  int64_t longest_ns = 0;
  for (size_t i = 1; i < running.size(); ++i) {
    EXPECT_GE(running[i].updates, running[i - 1].updates);
    const int64_t gap = running[i].timestamp_ns - running[i - 1].timestamp_ns;
    longest_ns = std::max(longest_ns, gap);
    if (gap <= 2 * kStatusPeriodMs * 1000000LL) ++within_two_periods;
  }
  EXPECT_GE(within_two_periods * 10, (running.size() - 1) * 9)
      << within_two_periods << " of " << running.size() - 1;
  EXPECT_LE(longest_ns, 10 * kStatusPeriodMs * 1000000LL);
  EXPECT_GT(running.back().updates, running.front().updates);
  // Checkpoints on their period too (1 s over 4 s, plus the final one).
  EXPECT_GE(c.checkpoints, 3u);
  std::filesystem::remove_all(run);
}

}  // namespace
}  // namespace cimarl
