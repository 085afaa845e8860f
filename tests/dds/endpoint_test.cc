// Writers and readers in one process: exact content, KEEP_ALL completeness and order,
// TRANSIENT_LOCAL late joiners, isolation of domains, reader resource limits, the participant
// behind a matched endpoint.
#include "common/dds/endpoint.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "common/dds/validation.h"
#include "common/transition.h"
#include "dds_test_util.h"

namespace cimarl::dds {
namespace {

using namespace std::chrono_literals;
using testing::test_domain;

constexpr TransitionLayout kSpread{3, 18, 5};

// `count` rows of kSpread (common/transition.h), every float distinct in its part.
std::vector<float> make_rows(uint32_t count, float base) {
  const size_t width = static_cast<size_t>(kSpread.row_width());
  std::vector<float> rows(count * width);
  for (size_t t = 0; t < count; ++t) {
    float* row = rows.data() + t * width;
    for (int k = 0; k < kSpread.joint_obs_dim(); ++k) {
      row[kSpread.obs_offset() + k] = base + 0.25f * (t * kSpread.joint_obs_dim() + k);
      row[kSpread.next_obs_offset() + k] = base - 0.125f * (t * kSpread.joint_obs_dim() + k);
    }
    // Actions are probability vectors: distinct values in [0, 1] (validation refuses others).
    for (int k = 0; k < kSpread.joint_act_dim(); ++k) {
      const size_t i = t * kSpread.joint_act_dim() + k;
      row[kSpread.act_offset() + k] =
          static_cast<float>((i * 37 + static_cast<size_t>(base * 10)) % 101) / 100.0f;
    }
    for (int j = 0; j < kSpread.n_agents; ++j) {
      row[kSpread.reward_offset(j)] = base * 0.001f * (t * kSpread.n_agents + j);
    }
    row[kSpread.terminal_offset()] = t % 7 == 0 ? 1.0f : 0.0f;
  }
  return rows;
}

cimarl_msg_TransitionBatch batch_message(const std::string& run_id, const std::vector<float>& rows,
                                         uint64_t sequence_number) {
  cimarl_msg_TransitionBatch msg;
  msg.run_id = const_cast<char*>(run_id.c_str());
  msg.fingerprint = 42;
  msg.worker_id = 7;
  msg.sequence_number = sequence_number;
  msg.policy_version = 3;
  msg.transitions =
      borrow_rows(kSpread, rows.data(), static_cast<uint32_t>(rows.size() / kSpread.row_width()));
  return msg;
}

// A Status whose strings point into the arguments (they must outlive it).
cimarl_msg_Status status_borrowing(const std::string& run_id, const std::string& experiment,
                                   const std::string& role) {
  cimarl_msg_Status status{};
  status.run_id = const_cast<char*>(run_id.c_str());
  status.experiment = const_cast<char*>(experiment.c_str());
  status.role = const_cast<char*>(role.c_str());
  return status;
}

// The rows arrive as they were written: same shape, count, and bytes.
TEST(DdsEndpoint, TransitionBatchRoundTripExact) {
  Participant participant(testing::loopback_options(test_domain(20)));
  Writer<cimarl_msg_TransitionBatch> writer(participant);
  Reader<cimarl_msg_TransitionBatch> reader(participant);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  const std::string run_id = testing::test_run_id();
  const std::vector<float> sent = make_rows(100, 1.5f);
  ASSERT_EQ(writer.write(batch_message(run_id, sent, 0)), WriteResult::kWritten);

  std::vector<float> received;
  uint32_t count = 0, n_agents = 0, obs_dim = 0, act_dim = 0;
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
          const cimarl_msg_TransitionBlock& b = msg.transitions;
          count = b.count;
          n_agents = b.n_agents;
          obs_dim = b.obs_dim;
          act_dim = b.act_dim;
          received.assign(b.rows._buffer, b.rows._buffer + b.rows._length);
        },
        1s);
  }
  ASSERT_EQ(n, 1u);
  EXPECT_EQ(count, 100u);
  EXPECT_EQ(n_agents, 3u);
  EXPECT_EQ(obs_dim, 18u);
  EXPECT_EQ(act_dim, 5u);
  ASSERT_EQ(received.size(), sent.size());
  EXPECT_EQ(std::memcmp(received.data(), sent.data(), sent.size() * sizeof(float)), 0);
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
            if (check_identity(msg.run_id, msg.fingerprint, {run_id, 42}) != DropReason::kNone) {
              return;
            }
            if (msg.sequence_number != received) ++out_of_order;
            tracker.observe(msg.worker_id, msg.sequence_number);
            ++received;
            if (received % 100 == 0) std::this_thread::sleep_for(1ms);
          },
          200ms);
    }
  });
  const std::vector<float> sent = make_rows(10, 0.5f);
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
  const std::string role = "worker", experiment = "x";
  cimarl_msg_Status status = status_borrowing(run_id, experiment, role);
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

// A KEEP_ALL reader holds at most reader_max_samples untaken samples: a reliable writer then
// waits (times out after max_blocking_time, the sample not sent) and, retried, loses nothing.
TEST(DdsEndpoint, FullKeepAllReaderMakesTheWriterWaitAndLosesNothing) {
  const std::string run_id = testing::test_run_id();
  Participant participant(testing::loopback_options(test_domain(27)));
  EndpointOptions options;  // one topic QoS in a participant: the same options for both
  options.reader_max_samples = 4;
  options.max_blocking_time = 20ms;
  Reader<cimarl_msg_SampleRequest> reader(participant, options);
  Writer<cimarl_msg_SampleRequest> writer(participant, options);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  cimarl_msg_SampleRequest request{const_cast<char*>(run_id.c_str()), 1, 0, 0, 256, 4};
  for (uint64_t id = 1; id <= 4; ++id) {
    request.request_id = id;
    ASSERT_EQ(writer.write(request), WriteResult::kWritten) << id;
  }
  request.request_id = 5;
  EXPECT_EQ(writer.write(request), WriteResult::kTimedOut);  // the reader is full
  EXPECT_EQ(writer.timeouts(), 1u);
  std::vector<uint64_t> got;
  auto take = [&] {
    reader.take([&](const cimarl_msg_SampleRequest& r) { got.push_back(r.request_id); });
  };
  take();
  EXPECT_EQ(got.size(), 4u);
  for (uint64_t id = 5; id <= 12;) {  // retried until the reader makes room: nothing lost
    request.request_id = id;
    if (writer.write(request) == WriteResult::kWritten) {
      ++id;
    } else {
      take();
    }
  }
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (got.size() < 12 && std::chrono::steady_clock::now() < deadline) {
    reader.wait(100ms);
    take();
  }
  std::vector<uint64_t> expected(12);
  for (uint64_t i = 0; i < 12; ++i) expected[i] = i + 1;
  EXPECT_EQ(got, expected);
}

// A status reader holds at most reader_max_instances (role, id) instances: samples of further
// instances are refused (the writer times out), those of the instances it has still arrive.
TEST(DdsEndpoint, StatusReaderHoldsAtMostItsInstances) {
  const std::string run_id = testing::test_run_id();
  Participant participant(testing::loopback_options(test_domain(28)));
  EndpointOptions options;
  options.reader_max_instances = 3;
  options.max_blocking_time = 20ms;
  Reader<cimarl_msg_Status> reader(participant, options);
  Writer<cimarl_msg_Status> writer(participant, options);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  const std::string role = "worker", experiment = "x";
  cimarl_msg_Status status = status_borrowing(run_id, experiment, role);
  int written = 0;
  for (uint64_t id = 0; id < 10; ++id) {
    status.instance_id = id;
    if (writer.write(status) == WriteResult::kWritten) ++written;
  }
  EXPECT_EQ(written, 3);
  status.instance_id = 1;  // an instance the reader has
  status.env_steps = 42;
  EXPECT_EQ(writer.write(status), WriteResult::kWritten);
  std::set<uint64_t> instances;
  uint64_t steps_of_1 = 0;
  reader.take([&](const cimarl_msg_Status& s) {
    instances.insert(s.instance_id);
    if (s.instance_id == 1) steps_of_1 = std::max(steps_of_1, s.env_steps);
  });
  EXPECT_EQ(instances, (std::set<uint64_t>{0, 1, 2}));
  EXPECT_EQ(steps_of_1, 42u);
}

// Discovery data names the participant of a matched writer (from a sample's publication
// handle) and of each matched reader.
TEST(DdsEndpoint, MatchedEndpointsNameTheirParticipant) {
  const std::string run_id = testing::test_run_id();
  Participant a(testing::loopback_options(test_domain(29)));
  Participant b(testing::loopback_options(test_domain(29)));
  auto guid_of = [](const Participant& p) {
    dds_guid_t g;
    EXPECT_EQ(dds_get_guid(p.handle(), &g), DDS_RETCODE_OK);
    ParticipantGuid out;
    std::memcpy(out.data(), g.v, out.size());
    return out;
  };
  Writer<cimarl_msg_SampleRequest> writer(a);
  Reader<cimarl_msg_SampleRequest> reader(b);
  ASSERT_TRUE(writer.wait_for_readers(1, 5s));
  EXPECT_EQ(reader_participants(writer), std::vector<ParticipantGuid>{guid_of(b)});
  EXPECT_EQ(writer.total_matched_readers(), 1u);
  cimarl_msg_SampleRequest request{const_cast<char*>(run_id.c_str()), 1, 1, 0, 256, 4};
  ASSERT_EQ(writer.write(request), WriteResult::kWritten);
  ASSERT_TRUE(reader.wait(5s));
  std::optional<ParticipantGuid> sender;
  reader.take([&](const cimarl_msg_SampleRequest&, const dds_sample_info_t& info) {
    sender = writer_participant(reader, info.publication_handle);
  });
  ASSERT_TRUE(sender.has_value());
  EXPECT_EQ(*sender, guid_of(a));
  EXPECT_NE(*sender, guid_of(b));
  EXPECT_FALSE(writer_participant(reader, 12345).has_value());  // no such writer
}

}  // namespace
}  // namespace cimarl::dds
