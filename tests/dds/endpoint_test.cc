// Writers and readers in one process: exact content, KEEP_ALL completeness and order,
// TRANSIENT_LOCAL late joiners, isolation of domains.
#include "common/dds/endpoint.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "common/dds/validation.h"
#include "dds_test_util.h"

namespace cimarl::dds {
namespace {

using namespace std::chrono_literals;
using testing::test_domain;

constexpr TransitionShape kSpread{3, 18, 5};

TransitionArrays make_transitions(uint32_t count, float base) {
  TransitionArrays arrays;
  arrays.resize(kSpread, count);
  for (size_t i = 0; i < arrays.obs.size(); ++i) arrays.obs[i] = base + 0.25f * i;
  // Actions are probability vectors: distinct values in [0, 1] (validation refuses others).
  for (size_t i = 0; i < arrays.actions.size(); ++i) {
    arrays.actions[i] =
        static_cast<float>((i * 37 + static_cast<size_t>(base * 10)) % 101) / 100.0f;
  }
  for (size_t i = 0; i < arrays.rewards.size(); ++i) arrays.rewards[i] = base * 0.001f * i;
  for (size_t i = 0; i < arrays.next_obs.size(); ++i) arrays.next_obs[i] = base - 0.125f * i;
  for (size_t i = 0; i < arrays.terminal.size(); ++i) arrays.terminal[i] = i % 7 == 0;
  return arrays;
}

cimarl_msg_TransitionBatch batch_message(const std::string& run_id, const TransitionArrays& a,
                                         uint64_t sequence_number) {
  cimarl_msg_TransitionBatch msg;
  msg.run_id = const_cast<char*>(run_id.c_str());
  msg.fingerprint = 42;
  msg.worker_id = 7;
  msg.sequence_number = sequence_number;
  msg.policy_version = 3;
  msg.transitions = borrow_block(a);
  return msg;
}

TEST(DdsEndpoint, TransitionBatchRoundTripExact) {
  Participant participant(testing::loopback_options(test_domain(20)));
  Writer<cimarl_msg_TransitionBatch> writer(participant);
  Reader<cimarl_msg_TransitionBatch> reader(participant);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  const std::string run_id = testing::test_run_id();
  const TransitionArrays sent = make_transitions(100, 1.5f);
  ASSERT_EQ(writer.write(batch_message(run_id, sent, 0)), WriteResult::kWritten);

  TransitionArrays received;
  size_t n = 0;
  const RunIdentity self{run_id, 42};
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (n == 0 && std::chrono::steady_clock::now() < deadline) {
    n = reader.take_wait(
        [&](const cimarl_msg_TransitionBatch& msg) {
          ASSERT_EQ(validate(msg, self, kSpread), DropReason::kNone);
          EXPECT_EQ(msg.worker_id, 7u);
          EXPECT_EQ(msg.sequence_number, 0u);
          EXPECT_EQ(msg.policy_version, 3u);
          copy_block(msg.transitions, received);
        },
        1s);
  }
  ASSERT_EQ(n, 1u);
  EXPECT_EQ(received.count, 100u);
  EXPECT_TRUE(received.shape == kSpread);
  EXPECT_EQ(received.obs, sent.obs);
  EXPECT_EQ(received.actions, sent.actions);
  EXPECT_EQ(received.rewards, sent.rewards);
  EXPECT_EQ(received.next_obs, sent.next_obs);
  EXPECT_EQ(received.terminal, sent.terminal);
}

TEST(DdsEndpoint, KeepAllDeliversEveryBatchInOrder) {
  constexpr uint64_t kMessages = 2000;
  const int domain_id = test_domain(21);
  const std::string run_id = testing::test_run_id();
  // Writer and reader on separate participants, the reader slower than the writer.
  Participant writer_participant(testing::loopback_options(domain_id));
  Participant reader_participant(testing::loopback_options(domain_id));
  Writer<cimarl_msg_TransitionBatch> writer(writer_participant);
  Reader<cimarl_msg_TransitionBatch> reader(reader_participant);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));

  SequenceTracker tracker;
  uint64_t received = 0, out_of_order = 0;
  std::thread consumer([&] {
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (received < kMessages && std::chrono::steady_clock::now() < deadline) {
      reader.take_wait(
          [&](const cimarl_msg_TransitionBatch& msg) {
            if (check_identity(msg.run_id, msg.fingerprint, {run_id, 42}) != DropReason::kNone)
              return;
            if (msg.sequence_number != received) ++out_of_order;
            tracker.observe(msg.worker_id, msg.sequence_number);
            ++received;
            if (received % 100 == 0) std::this_thread::sleep_for(1ms);
          },
          200ms);
    }
  });
  const TransitionArrays sent = make_transitions(10, 0.5f);
  for (uint64_t i = 0; i < kMessages; ++i) {
    ASSERT_TRUE(writer.write_retrying(batch_message(run_id, sent, i), 10)) << "message " << i;
  }
  consumer.join();
  EXPECT_EQ(received, kMessages);
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(tracker.gaps(), 0u);
  EXPECT_EQ(tracker.repeats(), 0u);
}

TEST(DdsEndpoint, PolicyWeightsLateJoinerGetsLastVersion) {
  const int domain_id = test_domain(22);
  const std::string run_id = testing::test_run_id();
  Participant learner(testing::loopback_options(domain_id));
  Writer<cimarl_msg_PolicyWeights> writer(learner);
  std::vector<float> params(250000);  // 1 MB
  for (uint64_t version = 1; version <= 3; ++version) {
    for (size_t i = 0; i < params.size(); ++i) params[i] = version + 1e-6f * i;
    ASSERT_EQ(writer.write(borrow_policy_weights(run_id, 9, version, params.data(), params.size())),
              WriteResult::kWritten);
  }
  // Joins after every write.
  Participant worker(testing::loopback_options(domain_id));
  Reader<cimarl_msg_PolicyWeights> reader(worker);
  std::vector<uint64_t> versions;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (versions.empty() && std::chrono::steady_clock::now() < deadline) {
    reader.take_wait(
        [&](const cimarl_msg_PolicyWeights& msg) {
          EXPECT_EQ(validate(msg, {run_id, 9}, 250000), DropReason::kNone);
          EXPECT_FLOAT_EQ(msg.params._buffer[10], 3 + 1e-5f);
          versions.push_back(msg.version);
        },
        500ms);
  }
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(versions[0], 3u);
}

TEST(DdsEndpoint, TwoDomainsAreIsolated) {
  const std::string run_id = testing::test_run_id();
  Participant a(testing::loopback_options(test_domain(23)));
  Participant b(testing::loopback_options(test_domain(24)));
  Writer<cimarl_msg_SampleRequest> writer_a(a);
  Reader<cimarl_msg_SampleRequest> reader_a(a);
  Reader<cimarl_msg_SampleRequest> reader_b(b);
  ASSERT_TRUE(writer_a.wait_for_readers(1, 5s));
  cimarl_msg_SampleRequest request{const_cast<char*>(run_id.c_str()), 1, 11, 0, 256, 4};
  ASSERT_EQ(writer_a.write(request), WriteResult::kWritten);
  size_t on_a = 0;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (on_a == 0 && std::chrono::steady_clock::now() < deadline) {
    on_a += reader_a.take_wait([](const cimarl_msg_SampleRequest&) {}, 500ms);
  }
  EXPECT_EQ(on_a, 1u);
  EXPECT_EQ(writer_a.matched_readers(), 1u);
  EXPECT_EQ(reader_b.take_wait([](const cimarl_msg_SampleRequest&) {}, 500ms), 0u);
  EXPECT_EQ(reader_b.matched_writers(), 0u);
}

TEST(DdsEndpoint, StatusKeepsLatestPerInstance) {
  const std::string run_id = testing::test_run_id();
  Participant participant(testing::loopback_options(test_domain(25)));
  Writer<cimarl_msg_Status> writer(participant);
  Reader<cimarl_msg_Status> reader(participant);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  std::string role = "worker", experiment = "x";
  cimarl_msg_Status status{};
  status.run_id = const_cast<char*>(run_id.c_str());
  status.experiment = const_cast<char*>(experiment.c_str());
  status.role = const_cast<char*>(role.c_str());
  for (uint64_t steps = 1; steps <= 10; ++steps) {
    status.instance_id = steps % 2;
    status.env_steps = steps;
    ASSERT_EQ(writer.write(status), WriteResult::kWritten);
  }
  ASSERT_TRUE(reader.wait(2s));
  uint64_t latest[2] = {0, 0};
  size_t taken = reader.take([&](const cimarl_msg_Status& s) {
    EXPECT_EQ(validate(s, {run_id, 0}), DropReason::kNone);
    latest[s.instance_id] = std::max(latest[s.instance_id], s.env_steps);
  });
  EXPECT_LE(taken, 8u);  // KEEP_LAST 4 per instance
  EXPECT_EQ(latest[0], 10u);
  EXPECT_EQ(latest[1], 9u);
}

TEST(DdsEndpoint, WaitTimesOutWithoutData) {
  Participant participant(testing::loopback_options(test_domain(26)));
  Reader<cimarl_msg_SampleBatch> reader(participant);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(reader.wait(100ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 90ms);
}

}  // namespace
}  // namespace cimarl::dds
