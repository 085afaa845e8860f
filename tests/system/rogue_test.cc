// A rogue participant on the run's domain publishes malformed (bad sizes, NaN, bad
// checksum) and mismatched (foreign run id, wrong fingerprint) samples on every topic while
// the roles train: none of it is used, all of it is counted by reason.
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/endpoint.h"
#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "distributed/learner_service.h"
#include "distributed/replay_service.h"
#include "distributed/rollout_service.h"
#include "tests/support/transition_rows.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using dds::DropReason;
using system_testing::test_domain;
using system_testing::test_run_id;

// The flavours of bad message: what the rogue changes in an otherwise valid sample.
enum class Fault { kForeignRun, kFingerprint, kBadSize, kNonFinite, kBadChecksum };

struct Rogue {
  explicit Rogue(const dds::Participant& p)
      : transitions(p), requests(p), batches(p), weights(p), status(p), budget(p) {}
  dds::Writer<cimarl_msg_TransitionBatch> transitions;
  dds::Writer<cimarl_msg_SampleRequest> requests;
  dds::Writer<cimarl_msg_SampleBatch> batches;
  dds::Writer<cimarl_msg_PolicyWeights> weights;
  dds::Writer<cimarl_msg_Status> status;
  dds::Writer<cimarl_msg_InsertBudget> budget;
};

const char* run_of(Fault f, const ServiceContext& ctx) {
  return f == Fault::kForeignRun ? "someone-else" : ctx.identity.run_id.c_str();
}
uint64_t fingerprint_of(Fault f, const ServiceContext& ctx) {
  return f == Fault::kFingerprint ? ctx.identity.fingerprint ^ 1 : ctx.identity.fingerprint;
}

// Rewards of 1e6 would wreck learning if used.
std::vector<float> rows_for(Fault f, const ServiceContext& ctx, uint32_t count) {
  std::vector<float> rows = test_support::filled_rows(ctx.layout, count, {0.5f, 0.2f, 1e6f, 0.5f});
  if (f == Fault::kNonFinite) rows[ctx.layout.reward_offset()] = std::nanf("");
  return rows;
}

// A block of the rows; of a float fewer than its count needs for kBadSize.
cimarl_msg_TransitionBlock block_for(Fault f, const ServiceContext& ctx,
                                     const std::vector<float>& rows) {
  cimarl_msg_TransitionBlock b = dds::borrow_rows(
      ctx.layout, rows.data(), static_cast<uint32_t>(rows.size() / ctx.layout.row_width()));
  if (f == Fault::kBadSize) --b.rows._length;
  return b;
}

TEST(SystemRogue, MalformedAndForeignMessagesAreDroppedAndCounted) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_warmup_transitions(200);
  cfg.mutable_dds()->set_run_id(test_run_id("rogue"));
  cfg.mutable_dds()->set_status_period_ms(20);
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(1);
  po.max_participants = 8;
  dds::Participant participant(po);
  dds::Participant rogue_participant(po);
  ReplayService replay(ctx, participant, {});
  LearnerService learner(ctx, participant, {});
  RolloutService worker(ctx, participant, {});
  Rogue rogue(rogue_participant);
  const auto second = std::chrono::seconds(1);
  ASSERT_TRUE(rogue.transitions.wait_for_readers(1, second));
  ASSERT_TRUE(rogue.requests.wait_for_readers(1, second));
  ASSERT_TRUE(rogue.batches.wait_for_readers(1, second));
  ASSERT_TRUE(rogue.weights.wait_for_readers(1, second));
  ASSERT_TRUE(rogue.status.wait_for_readers(1, second));  // the learner reads status
  ASSERT_TRUE(rogue.budget.wait_for_readers(1, second));  // the worker reads insert budgets

  std::atomic<bool> never{false};
  auto drive = [&](double seconds) {
    const double end = monotonic_seconds() + seconds;
    while (monotonic_seconds() < end) {
      worker.poll(std::chrono::nanoseconds(0), never);
      replay.poll(std::chrono::nanoseconds(0));
      learner.poll(std::chrono::nanoseconds(0));
      replay.publish_status();
      worker.publish_status();
      learner.publish_status();
    }
  };
  learner.publish_weights();
  drive(1.0);  // training is under way
  const uint64_t version_before = learner.counters().policy_version;
  ASSERT_GT(version_before, 0u);

  const Fault block_faults[] = {Fault::kForeignRun, Fault::kFingerprint, Fault::kBadSize,
                                Fault::kNonFinite};
  uint32_t learner_id = 0;
  for (const Fault f : block_faults) {
    const std::vector<float> a = rows_for(f, ctx, 10);
    cimarl_msg_TransitionBatch t{};
    t.run_id = const_cast<char*>(run_of(f, ctx));
    t.fingerprint = fingerprint_of(f, ctx);
    t.worker_id = 7;
    t.sequence_number = 1000;
    t.transitions = block_for(f, ctx, a);
    ASSERT_EQ(rogue.transitions.write(t), dds::WriteResult::kWritten);

    const std::vector<float> b = rows_for(f, ctx, 64);
    cimarl_msg_SampleBatch s{};
    s.run_id = const_cast<char*>(run_of(f, ctx));
    s.fingerprint = fingerprint_of(f, ctx);
    s.request_id = 1;
    s.learner_id = learner_id;  // 0 = the learner's own id below after the first pass
    s.transitions = block_for(f, ctx, b);
    ASSERT_EQ(rogue.batches.write(s), dds::WriteResult::kWritten);
  }
  const Fault request_faults[] = {Fault::kForeignRun, Fault::kFingerprint, Fault::kBadSize};
  for (const Fault f : request_faults) {
    cimarl_msg_SampleRequest q{};
    q.run_id = const_cast<char*>(run_of(f, ctx));
    q.fingerprint = fingerprint_of(f, ctx);
    q.request_id = 1;
    q.batch_size = f == Fault::kBadSize ? 0 : 64;
    q.n_batches = 1000;
    ASSERT_EQ(rogue.requests.write(q), dds::WriteResult::kWritten);
  }
  const size_t num_params = static_cast<size_t>(learner.algorithm().policy().num_params());
  const Fault weight_faults[] = {Fault::kForeignRun, Fault::kFingerprint, Fault::kBadSize,
                                 Fault::kNonFinite, Fault::kBadChecksum};
  for (const Fault f : weight_faults) {
    std::vector<float> params(num_params, 100.0f);
    if (f == Fault::kNonFinite) params[3] = std::numeric_limits<float>::infinity();
    const std::string run = run_of(f, ctx);
    cimarl_msg_PolicyWeights m =
        dds::borrow_policy_weights(run, fingerprint_of(f, ctx), 999999, params.data(),
                                   f == Fault::kBadSize ? params.size() - 1 : params.size());
    if (f == Fault::kBadChecksum) m.checksum ^= 0xdead;
    ASSERT_EQ(rogue.weights.write(m), dds::WriteResult::kWritten);
    // KEEP_LAST 1 on a keyless topic: take each before the next (or the learner's) replaces it.
    worker.poll(std::chrono::nanoseconds(0), never);
  }
  const Fault status_faults[] = {Fault::kForeignRun, Fault::kFingerprint, Fault::kNonFinite};
  for (const Fault f : status_faults) {
    cimarl_msg_Status st{};
    st.run_id = const_cast<char*>(run_of(f, ctx));
    st.fingerprint = fingerprint_of(f, ctx);
    st.experiment = const_cast<char*>("rogue");
    st.role = const_cast<char*>("replay");
    st.instance_id = 99 + static_cast<uint64_t>(f);
    st.insert_budget = 1u << 30;
    st.episode_return = f == Fault::kNonFinite ? std::nan("") : 0.0;
    ASSERT_EQ(rogue.status.write(st), dds::WriteResult::kWritten);
  }
  ASSERT_TRUE(rogue.weights.wait_for_acks(second));
  for (const Fault f : {Fault::kForeignRun, Fault::kFingerprint}) {
    cimarl_msg_InsertBudget b{};
    b.run_id = const_cast<char*>(run_of(f, ctx));
    b.fingerprint = fingerprint_of(f, ctx);
    b.budget = 1u << 30;  // would let the worker run far ahead if used
    ASSERT_EQ(rogue.budget.write(b), dds::WriteResult::kWritten);
    // KEEP_LAST 1 on a keyless topic: in the worker's reader, then taken, before the next.
    ASSERT_TRUE(rogue.budget.wait_for_acks(second));
    worker.poll(std::chrono::nanoseconds(0), never);
  }

  auto replay_done = [&] {
    const auto& d = replay.drops();
    return d.count_of(DropReason::kForeignRun) == 2 &&
           d.count_of(DropReason::kFingerprintMismatch) == 2 &&
           d.count_of(DropReason::kBadSize) == 2 && d.count_of(DropReason::kNonFinite) == 1;
  };
  auto learner_done = [&] {
    const auto& d = learner.drops();
    return d.count_of(DropReason::kForeignRun) == 2 &&
           d.count_of(DropReason::kFingerprintMismatch) == 2 &&
           d.count_of(DropReason::kBadSize) == 1 && d.count_of(DropReason::kNonFinite) == 2;
  };
  auto worker_done = [&] {
    const auto& d = worker.drops();
    return d.count_of(DropReason::kForeignRun) == 2 &&
           d.count_of(DropReason::kFingerprintMismatch) == 2 &&
           d.count_of(DropReason::kBadSize) == 1 && d.count_of(DropReason::kNonFinite) == 1 &&
           d.count_of(DropReason::kBadChecksum) == 1;
  };
  const double deadline = monotonic_seconds() + 10;
  while (!(replay_done() && learner_done() && worker_done()) && monotonic_seconds() < deadline) {
    drive(0.05);
  }
  drive(0.5);  // nothing more arrives: the counts stay exact
  EXPECT_TRUE(replay_done()) << "replay: foreign_run "
                             << replay.drops().count_of(DropReason::kForeignRun) << " fingerprint "
                             << replay.drops().count_of(DropReason::kFingerprintMismatch)
                             << " bad_size " << replay.drops().count_of(DropReason::kBadSize)
                             << " non_finite " << replay.drops().count_of(DropReason::kNonFinite);
  EXPECT_TRUE(learner_done()) << "learner: foreign_run "
                              << learner.drops().count_of(DropReason::kForeignRun)
                              << " fingerprint "
                              << learner.drops().count_of(DropReason::kFingerprintMismatch)
                              << " bad_size " << learner.drops().count_of(DropReason::kBadSize)
                              << " non_finite " << learner.drops().count_of(DropReason::kNonFinite);
  EXPECT_TRUE(worker_done()) << "worker: foreign_run "
                             << worker.drops().count_of(DropReason::kForeignRun) << " fingerprint "
                             << worker.drops().count_of(DropReason::kFingerprintMismatch)
                             << " bad_size " << worker.drops().count_of(DropReason::kBadSize)
                             << " non_finite " << worker.drops().count_of(DropReason::kNonFinite)
                             << " bad_checksum "
                             << worker.drops().count_of(DropReason::kBadChecksum);

  // Nothing of it was used: replay holds exactly the worker's transitions, in sequence;
  // served only the learner's requests; the worker acts with the learner's weights.
  std::atomic<bool> stop{false};
  ASSERT_TRUE(worker.flush(stop));
  const double drain_deadline = monotonic_seconds() + 5;
  while (replay.counters().transitions_stored < worker.counters().transitions_published &&
         monotonic_seconds() < drain_deadline) {
    replay.poll(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(replay.counters().transitions_stored, worker.counters().transitions_published);
  EXPECT_EQ(replay.counters().transition_gaps, 0u);
  EXPECT_EQ(replay.counters().requests, learner.counters().requests_sent);
  EXPECT_NE(worker.counters().policy_version, 999999u);
  EXPECT_NE(worker.counters().insert_budget, 1u << 30);
  EXPECT_GT(learner.counters().policy_version, version_before);
  const auto& params = learner.algorithm().policy().block();
  for (const float p : params) ASSERT_TRUE(std::isfinite(p));
}

// A peer of an older build (wire version 1: its fingerprint hashes the experiment without
// the wire field) sends well-formed transitions and a sample request: replay refuses them as
// older_wire, stores none of its rows and says so in its Status (dropped_older_wire), while
// the same messages with this build's fingerprint are taken.
TEST(SystemRogue, APeerOfAnOlderBuildIsRefusedByName) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_dds()->set_run_id(test_run_id("older_wire"));
  const ServiceContext ctx = make_service_context(cfg);
  ASSERT_NE(ctx.identity.older_wire_fingerprint, 0u);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(15);
  po.max_participants = 8;
  dds::Participant participant(po);
  dds::Participant older_participant(po);
  ReplayService replay(ctx, participant, {});
  Rogue older(older_participant);
  dds::Reader<cimarl_msg_Status> status(older_participant);
  const auto second = std::chrono::seconds(1);
  ASSERT_TRUE(older.transitions.wait_for_readers(1, second));
  ASSERT_TRUE(older.requests.wait_for_readers(1, second));

  const std::vector<float> rows = rows_for(Fault::kBadChecksum, ctx, 10);  // well-formed rows
  auto send = [&](uint64_t fingerprint, uint64_t sequence) {
    cimarl_msg_TransitionBatch t{};
    t.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
    t.fingerprint = fingerprint;
    t.worker_id = 7;
    t.sequence_number = sequence;
    t.transitions = block_for(Fault::kBadChecksum, ctx, rows);
    ASSERT_EQ(older.transitions.write(t), dds::WriteResult::kWritten);
  };
  send(ctx.identity.older_wire_fingerprint, 0);
  cimarl_msg_SampleRequest q{};
  q.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
  q.fingerprint = ctx.identity.older_wire_fingerprint;
  q.request_id = 1;
  q.batch_size = 64;
  q.n_batches = 1;
  ASSERT_EQ(older.requests.write(q), dds::WriteResult::kWritten);
  send(ctx.identity.fingerprint, 0);  // this build's: taken

  const double deadline = monotonic_seconds() + 10;
  while ((replay.drops().count_of(DropReason::kOlderWire) < 2 ||
          replay.counters().transitions_stored < 10) &&
         monotonic_seconds() < deadline) {
    replay.poll(std::chrono::milliseconds(5));
  }
  replay.poll(std::chrono::milliseconds(50));  // nothing more arrives: the counts stay exact
  EXPECT_EQ(replay.drops().count_of(DropReason::kOlderWire), 2u);
  EXPECT_EQ(replay.drops().total(), 2u);
  EXPECT_EQ(replay.counters().transitions_stored, 10u);
  EXPECT_EQ(replay.counters().requests, 0u);

  uint64_t reported = 0;
  const double status_deadline = monotonic_seconds() + 10;
  while (reported == 0 && monotonic_seconds() < status_deadline) {
    replay.publish_status();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    status.take([&](const cimarl_msg_Status& m) {
      if (std::string(m.role) == "replay") reported = m.dropped_older_wire;
    });
  }
  EXPECT_EQ(reported, 2u);
}

}  // namespace
}  // namespace cimarl
