// Validation of received messages: each kind of bad message is dropped with its reason.
#include "common/dds/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/dds/messages.h"
#include "common/transition.h"

namespace cimarl::dds {
namespace {

constexpr TransitionLayout kShape{2, 4, 3};

// 5 rows of kShape: observations 0.5, actions, rewards and terminal 0.
struct BatchFixture {
  std::string run_id = "run-a";
  std::vector<float> rows;
  cimarl_msg_TransitionBatch msg;
  explicit BatchFixture(uint32_t count = 5) : rows(count * kShape.row_width(), 0.0f) {
    for (uint32_t i = 0; i < count; ++i) {
      std::fill_n(entry(i, kShape.obs_offset()), kShape.joint_obs_dim(), 0.5f);
      std::fill_n(entry(i, kShape.next_obs_offset()), kShape.joint_obs_dim(), 0.5f);
    }
    msg.run_id = const_cast<char*>(run_id.c_str());
    msg.fingerprint = 77;
    msg.worker_id = 1;
    msg.sequence_number = 0;
    msg.policy_version = 0;
    msg.transitions = borrow_rows(kShape, rows.data(), count);
  }
  // Row `i`'s float at `offset` (TransitionLayout's offsets).
  float* entry(uint32_t i, int offset) {
    return rows.data() + static_cast<size_t>(i) * kShape.row_width() + offset;
  }
};

const RunIdentity kSelf{"run-a", 77};

TEST(DdsValidation, AcceptsGoodBatch) {
  BatchFixture f;
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNone);
}

TEST(DdsValidation, ForeignRunDropped) {
  BatchFixture f;
  f.run_id = "run-b";
  f.msg.run_id = const_cast<char*>(f.run_id.c_str());
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kForeignRun);
}

TEST(DdsValidation, FingerprintMismatchDropped) {
  BatchFixture f;
  f.msg.fingerprint = 78;
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kFingerprintMismatch);
}

TEST(DdsValidation, BadSizesDropped) {
  BatchFixture f;
  f.msg.transitions.obs_dim = 5;  // declared shape differs from the experiment
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kBadSize);
  BatchFixture g;
  g.msg.transitions.count = 6;  // declared count differs from the sequence lengths
  EXPECT_EQ(validate(g.msg, kSelf, kShape), DropReason::kBadSize);
  BatchFixture h;
  h.msg.transitions.rows._length -= 1;  // a row one float short (the old wire's octet flag)
  EXPECT_EQ(validate(h.msg, kSelf, kShape), DropReason::kBadSize);
  BatchFixture k;
  k.msg.transitions.rows._length = 4 * kShape.row_width();  // rows of 4, count 5
  EXPECT_EQ(validate(k.msg, kSelf, kShape), DropReason::kBadSize);
}

// Rows of the row format before per-agent episode ends (2 N floats shorter) are refused as
// bad_size, and the drop's detail names them for what they are.
TEST(DdsValidation, RowsOfTheOlderFormatAreRefusedAndNamed) {
  std::vector<float> old_rows(5 * kShape.legacy_row_width(), 0.0f);
  BatchFixture f;
  f.msg.transitions.rows._buffer = old_rows.data();
  f.msg.transitions.rows._length = static_cast<uint32_t>(old_rows.size());
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kBadSize);
  const std::string detail = block_size_detail(f.msg.transitions, kShape);
  EXPECT_NE(detail.find("row format 1"), std::string::npos) << detail;
  BatchFixture g;  // a short row of another width is not called the older format
  g.msg.transitions.rows._length -= 1;
  EXPECT_EQ(block_size_detail(g.msg.transitions, kShape), "");
}

TEST(DdsValidation, NonFiniteDropped) {
  BatchFixture f;
  *f.entry(1, kShape.next_obs_offset(1) + 3) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNonFinite);
  BatchFixture g;
  *g.entry(0, kShape.reward_offset(0)) = -std::numeric_limits<float>::infinity();
  EXPECT_EQ(validate(g.msg, kSelf, kShape), DropReason::kNonFinite);
  BatchFixture h;  // the terminal entry is a float like the rest
  *h.entry(4, kShape.terminal_offset()) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(validate(h.msg, kSelf, kShape), DropReason::kNonFinite);
}

TEST(DdsValidation, PolicyWeightsChecks) {
  const std::string run_id = "run-a";
  std::vector<float> params(100, 0.25f);
  cimarl_msg_PolicyWeights msg = borrow_policy_weights(run_id, 77, 5, params.data(), 100);
  EXPECT_EQ(validate(msg, kSelf, 100), DropReason::kNone);
  EXPECT_EQ(validate(msg, kSelf, 101), DropReason::kBadSize);
  params[7] = 0.5f;  // bytes changed after the checksum
  EXPECT_EQ(validate(msg, kSelf, 100), DropReason::kBadChecksum);
  params[7] = std::nanf("");
  EXPECT_EQ(validate(msg, kSelf, 100), DropReason::kNonFinite);
}

TEST(DdsValidation, SampleRequestNeedsPositiveSizes) {
  const std::string run_id = "run-a";
  cimarl_msg_SampleRequest request{const_cast<char*>(run_id.c_str()), 77, 1, 0, 256, 4};
  EXPECT_EQ(validate(request, kSelf), DropReason::kNone);
  request.batch_size = 0;
  EXPECT_EQ(validate(request, kSelf), DropReason::kBadSize);
  request.batch_size = kMaxRequestBatchSize;
  request.n_batches = kMaxRequestBatches;
  EXPECT_EQ(validate(request, kSelf), DropReason::kNone);
  request.batch_size = kMaxRequestBatchSize + 1;
  EXPECT_EQ(validate(request, kSelf), DropReason::kOutOfRange);
  request.batch_size = 256;
  request.n_batches = kMaxRequestBatches + 1;
  EXPECT_EQ(validate(request, kSelf), DropReason::kOutOfRange);
}

// What no honest worker sends: an action outside [0, 1] (actions are probability vectors),
// a terminal flag other than 0 or 1. Counted as malformed.
TEST(DdsValidation, TransitionValuesOutOfRangeDropped) {
  {
    BatchFixture f;
    for (uint32_t i = 0; i < 5; ++i) {
      std::fill_n(f.entry(i, kShape.act_offset()), kShape.joint_act_dim(), 1.0f);
    }
    *f.entry(0, kShape.act_offset()) = 0.0f;
    *f.entry(2, kShape.terminal_offset()) = 1.0f;
    EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNone);
  }
  // Every action entry of every row is checked (agent 1's last action of row 3 here).
  for (const float bad : {-0.01f, 1.01f, 1e30f}) {
    BatchFixture f;
    *f.entry(3, kShape.act_offset(1) + 2) = bad;
    EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange) << bad;
  }
  for (const float bad : {2.0f, 0.5f, -1.0f, 1e-30f}) {
    BatchFixture f;
    *f.entry(4, kShape.terminal_offset()) = bad;
    EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange) << bad;
  }
  // Every agent's done and frozen entries are flags too (row format 2, common/transition.h).
  for (const int offset : {kShape.done_offset(0), kShape.done_offset(1), kShape.frozen_offset(0),
                           kShape.frozen_offset(1)}) {
    BatchFixture ok;
    *ok.entry(2, offset) = 1.0f;
    EXPECT_EQ(validate(ok.msg, kSelf, kShape), DropReason::kNone) << offset;
    for (const float bad : {0.5f, -1.0f, 2.0f}) {
      BatchFixture f;
      *f.entry(2, offset) = bad;
      EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange) << offset << " " << bad;
    }
  }
  {  // an action-sized value in the rewards or observations is not an action
    BatchFixture f;
    *f.entry(1, kShape.reward_offset(0)) = 7.0f;
    *f.entry(1, kShape.obs_offset(1)) = -3.0f;
    EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNone);
  }
  DropCounter drops("test");
  drops.count(DropReason::kOutOfRange, "detail");
  EXPECT_EQ(drops.malformed(), 1u);
  EXPECT_EQ(drops.foreign(), 0u);
  EXPECT_STREQ(drop_reason_name(DropReason::kOutOfRange), "out_of_range");
}

TEST(DdsValidation, TransitionCountsAndNumbersInRange) {
  {
    BatchFixture f(0);
    EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange);  // no transitions
  }
  BatchFixture f;
  f.msg.sequence_number = kMaxCount - 1;
  f.msg.policy_version = kMaxCount - 1;
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNone);
  f.msg.sequence_number = kMaxCount;
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange);
  f.msg.sequence_number = 0;
  f.msg.policy_version = ~uint64_t{0};
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange);
  f.msg.policy_version = 0;
  f.msg.worker_id = 65535;
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kNone);
  f.msg.worker_id = 65536;  // beyond the worker ids of common/random_streams.h
  EXPECT_EQ(validate(f.msg, kSelf, kShape), DropReason::kOutOfRange);
}

TEST(DdsValidation, PolicyWeightsVersionInRange) {
  const std::string run_id = "run-a";
  std::vector<float> params(10, 0.25f);
  EXPECT_EQ(
      validate(borrow_policy_weights(run_id, 77, kMaxCount - 1, params.data(), 10), kSelf, 10),
      DropReason::kNone);
  EXPECT_EQ(validate(borrow_policy_weights(run_id, 77, kMaxCount, params.data(), 10), kSelf, 10),
            DropReason::kOutOfRange);
}

// A Status of the run's roles: known role, counts below kMaxCount, wait fraction in [0, 1].
TEST(DdsValidation, StatusFieldsInRange) {
  std::string run_id = "run-a", role = "worker", experiment = "scenario=x";
  cimarl_msg_Status st{};
  st.run_id = const_cast<char*>(run_id.c_str());
  st.fingerprint = 77;
  st.role = const_cast<char*>(role.c_str());
  st.experiment = experiment.data();
  st.instance_id = 65535;
  st.episodes = kMaxCount - 1;
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kNone);
  for (const char* known : kStatusRoles) {
    role = known;
    st.role = const_cast<char*>(role.c_str());
    EXPECT_EQ(validate(st, kSelf, 2), DropReason::kNone) << known;
  }
  role = "observer";  // a role that publishes no status in a run
  st.role = const_cast<char*>(role.c_str());
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kOutOfRange);
  EXPECT_EQ(validate(st, kSelf), DropReason::kNone);  // any role for other readers (dds_bench)
  role = "worker";
  st.role = const_cast<char*>(role.c_str());
  st.instance_id = 65536;  // worker ids are at most 65,535 (common/random_streams.h)
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kOutOfRange);
  st.instance_id = 3;
  st.episodes = kMaxCount;
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kOutOfRange);
  st.episodes = 0;
  st.dropped_older_wire = ~uint64_t{0};
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kOutOfRange);
  st.dropped_older_wire = 0;
  st.wait_fraction = 1.5;
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kOutOfRange);
  st.wait_fraction = std::nan("");
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kNonFinite);
  st.wait_fraction = 0.25;
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kNone);
}

TEST(DdsValidation, InsertBudgetIdentityAndRange) {
  const RunIdentity self = make_run_identity("run-a", {"simple_spread", 3, 18, 5, "maddpg"});
  std::string run_id = "run-a";
  cimarl_msg_InsertBudget b{};
  b.run_id = run_id.data();
  b.fingerprint = self.fingerprint;
  b.budget = 300;
  EXPECT_EQ(validate(b, self), DropReason::kNone);
  b.budget = kMaxCount;
  EXPECT_EQ(validate(b, self), DropReason::kOutOfRange);
  b.budget = 300;
  b.fingerprint = self.older_wire_fingerprint;
  EXPECT_EQ(validate(b, self), DropReason::kOlderWire);
  b.fingerprint = self.fingerprint + 1;
  EXPECT_EQ(validate(b, self), DropReason::kFingerprintMismatch);
  std::string other = "run-b";
  b.fingerprint = self.fingerprint;
  b.run_id = other.data();
  EXPECT_EQ(validate(b, self), DropReason::kForeignRun);
}

TEST(DdsValidation, WorkerProgressIdentitySizesAndRange) {
  const RunIdentity self = make_run_identity("run-a", {"simple_spread", 3, 18, 5, "maddpg"});
  std::string run_id = "run-a";
  std::vector<double> metrics = {0.5, 1.0};
  cimarl_msg_WorkerProgress p{};
  p.run_id = run_id.data();
  p.fingerprint = self.fingerprint;
  p.worker_id = 3;
  p.process_id = 1234;
  p.episodes = 10;
  p.env_steps = 250;
  p.episode_metrics = borrow_sequence(metrics.data(), metrics.size());
  EXPECT_EQ(validate(p, self, 2), DropReason::kNone);
  EXPECT_EQ(validate(p, self, 3), DropReason::kBadSize);
  p.episode_metrics = {};
  EXPECT_EQ(validate(p, self, 3), DropReason::kNone);  // none yet
  p.episode_metrics = borrow_sequence(metrics.data(), metrics.size());
  metrics[1] = std::nan("");
  EXPECT_EQ(validate(p, self, 2), DropReason::kNonFinite);
  metrics[1] = 1.0;
  p.episode_return = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(p, self, 2), DropReason::kNonFinite);
  p.episode_return = -3;
  p.worker_id = 65536;  // worker ids are at most 65,535 (common/random_streams.h)
  EXPECT_EQ(validate(p, self, 2), DropReason::kOutOfRange);
  p.worker_id = 3;
  p.episodes = kMaxCount;
  EXPECT_EQ(validate(p, self, 2), DropReason::kOutOfRange);
  p.episodes = 10;
  p.env_steps = kMaxCount;
  EXPECT_EQ(validate(p, self, 2), DropReason::kOutOfRange);
  p.env_steps = 250;
  p.fingerprint = self.older_wire_fingerprint;
  EXPECT_EQ(validate(p, self, 2), DropReason::kOlderWire);
}

TEST(DdsValidation, RefusalsAreCountedApart) {
  DropCounter drops("test");
  drops.count(DropReason::kOverLimit, "queue full");
  drops.count(DropReason::kOverLimit, "queue full");
  drops.count(DropReason::kBadSize, "short");
  EXPECT_EQ(drops.refused(), 2u);
  EXPECT_EQ(drops.malformed(), 1u);
  EXPECT_EQ(drops.foreign(), 0u);
  EXPECT_EQ(drops.total(), 3u);
  EXPECT_STREQ(drop_reason_name(DropReason::kOverLimit), "over_limit");
  EXPECT_TRUE(is_refusal(DropReason::kOverLimit));
  EXPECT_FALSE(is_refusal(DropReason::kOutOfRange));
}

TEST(DdsValidation, DropCounterCountsByReason) {
  DropCounter drops("replay");
  drops.count(DropReason::kForeignRun, "cimarl/transitions from worker 3");
  drops.count(DropReason::kForeignRun, "cimarl/transitions from worker 3");
  drops.count(DropReason::kNonFinite, "cimarl/transitions from worker 1");
  drops.count(DropReason::kNone, "");
  EXPECT_EQ(drops.count_of(DropReason::kForeignRun), 2u);
  EXPECT_EQ(drops.foreign(), 2u);
  EXPECT_EQ(drops.malformed(), 1u);
}

TEST(DdsValidation, FingerprintDependsOnEveryField) {
  const ExperimentDescription base{"simple_spread", 3, 18, 5, "maddpg"};
  const uint64_t f = experiment_fingerprint(base);
  EXPECT_EQ(f, experiment_fingerprint(base));
  auto changed = base;
  changed.algorithm = "cimaddpg";
  EXPECT_NE(f, experiment_fingerprint(changed));
  changed = base;
  changed.n_agents = 4;
  EXPECT_NE(f, experiment_fingerprint(changed));
  changed = base;
  changed.obs_dim = 19;
  EXPECT_NE(f, experiment_fingerprint(changed));
}

// Builds of the previous wire version (2: control inside Status, issue 20) hash the
// experiment with wire=2; their messages are refused as older_wire, named apart from another
// experiment's.
TEST(DdsValidation, APeerOfThePreviousWireVersionIsRefusedByName) {
  const ExperimentDescription now{"simple_spread", 3, 18, 5, "maddpg"};
  EXPECT_EQ(now.wire_version, kWireVersion);
  EXPECT_EQ(kWireVersion, 3u);
  EXPECT_EQ(describe_experiment(now),
            "scenario=simple_spread agents=3 obs_dim=18 act_dim=5 algorithm=maddpg wire=3");
  ExperimentDescription older = now;
  older.wire_version = 2;
  EXPECT_EQ(describe_experiment(older),
            "scenario=simple_spread agents=3 obs_dim=18 act_dim=5 algorithm=maddpg wire=2");
  ExperimentDescription first = now;
  first.wire_version = 1;  // builds of wire version 1 had no wire field
  EXPECT_EQ(describe_experiment(first),
            "scenario=simple_spread agents=3 obs_dim=18 act_dim=5 algorithm=maddpg");
  const RunIdentity self = make_run_identity("run-a", now);
  EXPECT_EQ(self.fingerprint, experiment_fingerprint(now));
  EXPECT_EQ(self.older_wire_fingerprint, experiment_fingerprint(older));
  EXPECT_NE(self.fingerprint, self.older_wire_fingerprint);

  std::string run_id = "run-a", role = "worker", experiment = describe_experiment(older);
  cimarl_msg_Status st{};
  st.run_id = run_id.data();
  st.role = role.data();
  st.experiment = experiment.data();
  st.fingerprint = self.fingerprint;
  EXPECT_EQ(validate(st, self, 0), DropReason::kNone);
  st.fingerprint = self.older_wire_fingerprint;
  EXPECT_EQ(validate(st, self, 0), DropReason::kOlderWire);
  ExperimentDescription other = older;
  other.algorithm = "ddpg";  // another experiment of the older build: not named older_wire
  st.fingerprint = experiment_fingerprint(other);
  EXPECT_EQ(validate(st, self, 0), DropReason::kFingerprintMismatch);
  EXPECT_EQ(check_identity("run-a", self.older_wire_fingerprint, self), DropReason::kOlderWire);
  // Without an older fingerprint (0) nothing is taken for one.
  EXPECT_EQ(check_identity("run-a", 0, RunIdentity{"run-a", 77}), DropReason::kFingerprintMismatch);

  EXPECT_STREQ(drop_reason_name(DropReason::kOlderWire), "older_wire");
  EXPECT_TRUE(is_foreign(DropReason::kOlderWire));
  DropCounter drops("replay");
  drops.count(DropReason::kOlderWire, "topic cimarl/transitions, worker 0");
  EXPECT_EQ(drops.foreign(), 1u);
  EXPECT_EQ(drops.total(), 1u);
}

TEST(DdsValidation, StatusEpisodeMetricsChecked) {
  std::string run_id = "run-a", role = "worker", experiment = "scenario=x";
  cimarl_msg_Status st{};
  st.run_id = const_cast<char*>(run_id.c_str());
  st.fingerprint = 77;
  st.role = role.data();
  st.experiment = experiment.data();
  EXPECT_EQ(validate(st, kSelf, 3), DropReason::kNone);  // no episodes run: no metrics
  std::vector<double> metrics = {0.5, 0.1, 231.0};
  st.episode_metrics = borrow_sequence(metrics.data(), metrics.size());
  EXPECT_EQ(validate(st, kSelf, 3), DropReason::kNone);
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kBadSize);  // another scenario's metrics
  EXPECT_EQ(validate(st, kSelf), DropReason::kNone);        // any count
  metrics[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(validate(st, kSelf, 3), DropReason::kNonFinite);
  st.episode_metrics._length = 0;
  st.episode_return = std::nan("");
  EXPECT_EQ(validate(st, kSelf, 3), DropReason::kNonFinite);
}

// Every reader makes a std::string of the role (on_status, take_statuses): a Status without
// one is dropped, not dereferenced.
TEST(DdsValidation, StatusWithoutRoleOrExperimentDropped) {
  std::string run_id = "run-a", role = "replay", experiment = "scenario=x";
  cimarl_msg_Status st{};
  st.run_id = const_cast<char*>(run_id.c_str());
  st.fingerprint = 77;
  st.role = role.data();
  st.experiment = experiment.data();
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kNone);
  st.role = nullptr;
  EXPECT_EQ(validate(st, kSelf, 2), DropReason::kBadSize);
  st.role = role.data();
  st.experiment = nullptr;
  EXPECT_EQ(validate(st, kSelf), DropReason::kBadSize);
}

// The learner takes only batches of the size it asked for (learner_service.cc on_batch).
TEST(DdsValidation, SampleBatchOfAnotherSizeDropped) {
  BatchFixture f;  // 5 transitions
  cimarl_msg_SampleBatch b{};
  b.run_id = f.msg.run_id;
  b.fingerprint = f.msg.fingerprint;
  b.transitions = f.msg.transitions;
  EXPECT_EQ(validate(b, kSelf, kShape), DropReason::kNone);
  EXPECT_EQ(validate(b, kSelf, kShape, 5), DropReason::kNone);
  EXPECT_EQ(validate(b, kSelf, kShape, 4), DropReason::kBadSize);
  b.fingerprint = 78;  // identity is checked first
  EXPECT_EQ(validate(b, kSelf, kShape, 4), DropReason::kFingerprintMismatch);
}

// The learner uses a batch's rows as they came, so their terminal entries must be flags too;
// sizes and finiteness as in a TransitionBatch.
TEST(DdsValidation, SampleBatchRowsChecked) {
  BatchFixture f;
  cimarl_msg_SampleBatch b{};
  b.run_id = f.msg.run_id;
  b.fingerprint = f.msg.fingerprint;
  b.transitions = f.msg.transitions;
  *f.entry(3, kShape.terminal_offset()) = 1.0f;
  EXPECT_EQ(validate(b, kSelf, kShape, 5), DropReason::kNone);
  *f.entry(3, kShape.terminal_offset()) = 0.25f;
  EXPECT_EQ(validate(b, kSelf, kShape, 5), DropReason::kOutOfRange);
  *f.entry(3, kShape.terminal_offset()) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(b, kSelf, kShape, 5), DropReason::kNonFinite);
  *f.entry(3, kShape.terminal_offset()) = 0.0f;
  b.transitions.rows._length += 1;
  EXPECT_EQ(validate(b, kSelf, kShape, 5), DropReason::kBadSize);
}

TEST(DdsValidation, SequenceTrackerCountsGapsRepeatsRestarts) {
  SequenceTracker tracker;
  EXPECT_EQ(tracker.observe(1, 0), 0u);
  EXPECT_EQ(tracker.observe(1, 1), 0u);
  EXPECT_EQ(tracker.observe(1, 4), 2u);
  EXPECT_EQ(tracker.observe(2, 0), 0u);
  EXPECT_EQ(tracker.observe(1, 4), 0u);
  EXPECT_EQ(tracker.observe(1, 0), 0u);  // worker 1 restarted
  EXPECT_EQ(tracker.observe(1, 1), 0u);
  EXPECT_EQ(tracker.gaps(), 2u);
  EXPECT_EQ(tracker.repeats(), 1u);
  EXPECT_EQ(tracker.restarts(), 1u);
}

TEST(DdsValidation, SequenceTrackerCountsEachWorkerApart) {
  SequenceTracker tracker;
  tracker.observe(7, 0, 100, 3);
  tracker.observe(7, 1, 100, 4);
  tracker.observe(7, 3, 50, 6);  // batch 2 lost
  tracker.observe(9, 0, 20, 1);
  tracker.observe(9, 1, 20, 2);
  tracker.observe(9, 1, 20, 2);  // delivered twice
  tracker.observe(9, 0, 20, 2);  // restarted
  ASSERT_EQ(tracker.workers().size(), 2u);
  const WorkerSequence& a = tracker.workers().at(7);
  EXPECT_EQ(a.batches, 3u);
  EXPECT_EQ(a.transitions, 250u);
  EXPECT_EQ(a.gaps, 1u);
  EXPECT_EQ(a.repeats, 0u);
  EXPECT_EQ(a.next_expected, 4u);
  EXPECT_EQ(a.policy_version, 6u);
  const WorkerSequence& b = tracker.workers().at(9);
  EXPECT_EQ(b.batches, 4u);
  EXPECT_EQ(b.transitions, 80u);
  EXPECT_EQ(b.gaps, 0u);
  EXPECT_EQ(b.repeats, 1u);
  EXPECT_EQ(b.restarts, 1u);
  EXPECT_EQ(b.next_expected, 1u);
  EXPECT_EQ(tracker.gaps(), 1u);
  EXPECT_EQ(tracker.repeats(), 1u);
  EXPECT_EQ(tracker.restarts(), 1u);
}

// Beyond max_workers, new worker ids are not admitted; the known ones go on exactly.
TEST(DdsValidation, SequenceTrackerAdmitsAtMostItsLimit) {
  SequenceTracker tracker(3);
  for (uint32_t w = 0; w < 3; ++w) {
    ASSERT_TRUE(tracker.admits(w));
    tracker.observe(w, 0);
  }
  for (uint32_t w = 3; w < 1000; ++w) {
    EXPECT_FALSE(tracker.admits(w));
    EXPECT_EQ(tracker.observe(w, 1000), 0u);  // ignored: no gap counted
  }
  EXPECT_EQ(tracker.size(), 3u);
  EXPECT_TRUE(tracker.admits(1));
  EXPECT_EQ(tracker.observe(1, 3), 2u);
  EXPECT_EQ(tracker.gaps(), 2u);
  // A restored table larger than the limit is kept whole and admits no new id.
  std::unordered_map<uint32_t, WorkerSequence> restored;
  for (uint32_t w = 0; w < 5; ++w) restored[w].next_expected = 10;
  tracker.restore(restored, 0, 0, 0);
  EXPECT_EQ(tracker.size(), 5u);
  EXPECT_TRUE(tracker.admits(4));
  EXPECT_FALSE(tracker.admits(5));
}

}  // namespace
}  // namespace cimarl::dds
