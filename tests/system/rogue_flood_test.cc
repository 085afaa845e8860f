// A rogue participant that passes the identity check (this run's id and fingerprint, and
// well-formed messages) floods every topic past the bounds of config limits.*: many fake
// worker ids, sample requests, fake worker processes (cimarl/worker_progress), statuses with
// fake insert budgets (a Status steers nothing: the budget is cimarl/insert_budget's, control
// apart from telemetry), more samples than the readers hold. The tables stay at their limits, every
// refusal is counted by reason, and training goes on (docs/distributed.md, Integrity).
//
// Exact counts: the floods that reach replay arrive before the warm-up, when replay serves
// nothing, so what it queues and refuses depends on the order of arrival only (one writer:
// the order written); the others are counted by tables that nothing else changes meanwhile.
// Where DDS alone decides (reader resource limits), the test asserts that the writer waited.
#include <unistd.h>
#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config.h"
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
using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using system_testing::last_json_line;
using system_testing::launch_argv;
using system_testing::LaunchProcess;
using system_testing::temp_dir;
using system_testing::test_domain;
using system_testing::test_run_id;
using system_testing::wait_until;

constexpr uint32_t kLearnerId = 50000;         // above every learner id the rogue uses
constexpr uint64_t kRogueBudget = 1ull << 30;  // would let the worker run far ahead if used

// Resident memory of this process (VmRSS of /proc/self/status), kB.
int64_t resident_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

// The rogue's writers wait only briefly for a full reader, then try again (its problem).
struct Rogue {
  static dds::EndpointOptions options() {
    dds::EndpointOptions o;
    o.max_blocking_time = milliseconds(5);
    return o;
  }
  explicit Rogue(const dds::Participant& p)
      : transitions(p, options()),
        requests(p, options()),
        batches(p, options()),
        weights(p, options()),
        status(p, options()),
        progress(p, options()) {}
  dds::Writer<cimarl_msg_TransitionBatch> transitions;
  dds::Writer<cimarl_msg_SampleRequest> requests;
  dds::Writer<cimarl_msg_SampleBatch> batches;
  dds::Writer<cimarl_msg_PolicyWeights> weights;
  dds::Writer<cimarl_msg_Status> status;
  dds::Writer<cimarl_msg_WorkerProgress> progress;
};

// Writes until accepted (a full reader makes room when its role takes), counting the attempts
// that timed out into `waits`; false after 20 s or once `abort` is set.
template <class T>
bool write_until_taken(dds::Writer<T>& writer, const T& msg, std::atomic<uint64_t>* waits = nullptr,
                       const std::atomic<bool>* abort = nullptr) {
  const auto deadline = std::chrono::steady_clock::now() + seconds(20);
  while (writer.write(msg) != dds::WriteResult::kWritten) {
    if (waits != nullptr) ++*waits;
    if (std::chrono::steady_clock::now() > deadline || (abort != nullptr && abort->load())) {
      return false;
    }
  }
  return true;
}

std::vector<float> plausible(const ServiceContext& ctx, uint32_t count) {
  return test_support::filled_rows(ctx.layout, count, {0.25f, 0.2f, 0.0f, 0.25f});
}

cimarl_msg_Status rogue_status(const ServiceContext& ctx, const char* role, uint64_t instance,
                               int64_t pid, uint64_t insert_budget) {
  cimarl_msg_Status st{};
  st.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
  st.fingerprint = ctx.identity.fingerprint;
  st.experiment = const_cast<char*>(ctx.experiment_text.c_str());
  st.role = const_cast<char*>(role);
  st.instance_id = instance;
  st.process_id = pid;
  st.insert_budget = insert_budget;
  return st;
}

cimarl_msg_WorkerProgress rogue_progress(const ServiceContext& ctx, uint32_t worker_id,
                                         int32_t pid) {
  cimarl_msg_WorkerProgress p{};
  p.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
  p.fingerprint = ctx.identity.fingerprint;
  p.worker_id = worker_id;
  p.process_id = pid;
  p.episodes = 1000;  // would bring the learner's schedule forward if counted
  return p;
}

// Every count by reason of `drops`, for messages.
std::string describe(const dds::DropCounter& drops) {
  std::ostringstream s;
  for (size_t r = 1; r < dds::kDropReasonCount; ++r) {
    const auto reason = static_cast<DropReason>(r);
    s << dds::drop_reason_name(reason) << "=" << drops.count_of(reason) << " ";
  }
  return s.str();
}

TEST(SystemRogueFlood, TablesStayBoundedRefusalsAreCountedTrainingGoesOn) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_warmup_transitions(1000);
  cfg.mutable_dds()->set_run_id(test_run_id("rogue_flood"));
  cfg.mutable_dds()->set_status_period_ms(20);
  config::LimitsConfig* limits = cfg.mutable_limits();
  limits->set_max_pending_requests(16);
  limits->set_max_pending_requests_per_learner(4);
  limits->set_max_tracked_workers(8);
  limits->set_max_worker_reports(8);
  limits->set_transitions_reader_samples(16);
  limits->set_requests_reader_samples(16);
  limits->set_batches_reader_samples(16);
  limits->set_status_reader_instances(64);
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(12);
  po.max_participants = 8;
  dds::Participant participant(po);
  dds::Participant rogue_participant(po);
  ReplayService replay(ctx, participant, {});
  LearnerServiceOptions learner_options;
  learner_options.learner_id = kLearnerId;
  learner_options.resend_after = milliseconds(2000);
  LearnerService learner(ctx, participant, learner_options);
  RolloutService worker(ctx, participant, {});
  Rogue rogue(rogue_participant);
  ASSERT_TRUE(rogue.transitions.wait_for_readers(1, seconds(5)));
  ASSERT_TRUE(rogue.requests.wait_for_readers(1, seconds(5)));
  ASSERT_TRUE(rogue.batches.wait_for_readers(1, seconds(5)));
  ASSERT_TRUE(rogue.weights.wait_for_readers(1, seconds(5)));
  ASSERT_TRUE(rogue.status.wait_for_readers(1, seconds(5)));  // the learner's
  ASSERT_TRUE(rogue.progress.wait_for_readers(1, seconds(5)));

  std::atomic<bool> never{false};
  uint64_t most_pending = 0;  // the most sample requests replay ever held
  auto poll_replay = [&] {
    replay.poll(std::chrono::nanoseconds(0));
    most_pending = std::max(most_pending, replay.counters().pending_requests);
  };
  auto drive_until = [&](const std::function<bool()>& done, double seconds_max) {
    const double end = monotonic_seconds() + seconds_max;
    while (!done() && monotonic_seconds() < end) {
      worker.poll(std::chrono::nanoseconds(0), never);
      poll_replay();
      learner.poll(std::chrono::nanoseconds(0));
      replay.publish_status();
      worker.publish_status();
      learner.publish_status();
    }
    return done();
  };

  // 1. Before the warm-up: the worker's first batch is stored, the learner knows the worker
  //    and its requests wait at replay (nothing is served yet).
  learner.publish_weights();
  ASSERT_TRUE(drive_until([&] { return worker.counters().transitions_published > 0; }, 10));
  const uint64_t real_published = worker.counters().transitions_published;
  ASSERT_LT(real_published, 1000u);
  // Every request the learner sent is queued (or refused, should it have asked again).
  auto requests_taken = [&] {
    return replay.counters().requests + replay.drops().count_of(DropReason::kOverLimit) ==
           learner.counters().requests_sent;
  };
  const double settle_end = monotonic_seconds() + 5;
  while (!(replay.counters().transitions_stored == real_published &&
           learner.counters().worker_reports == 1 && learner.counters().requests_sent > 0 &&
           requests_taken()) &&
         monotonic_seconds() < settle_end) {
    poll_replay();
    learner.poll(std::chrono::nanoseconds(0));
    worker.publish_status();
  }
  ASSERT_EQ(replay.counters().transitions_stored, real_published);
  ASSERT_EQ(replay.counters().tracked_workers, 1u);
  ASSERT_EQ(learner.counters().worker_reports, 1u);
  ASSERT_TRUE(requests_taken());
  ASSERT_EQ(replay.counters().batches_served, 0u);
  const uint64_t pending_before = replay.counters().pending_requests;
  const uint64_t over_limit_before = replay.drops().count_of(DropReason::kOverLimit);
  ASSERT_GT(pending_before, 0u);
  ASSERT_LE(pending_before, 4u);  // limits.max_pending_requests_per_learner
  ASSERT_EQ(replay.drops().total(), over_limit_before);
  const int64_t rss_before_kb = resident_kb();

  // 2. The flood, from a thread of its own (its writers wait while the readers are full).
  constexpr uint32_t kFakeWorkers = 100, kFakeLearners = 100;
  const uint32_t round = static_cast<uint32_t>(ctx.batches_per_round);
  std::atomic<int> transitions_written{0};
  std::atomic<uint64_t> transition_waits{0}, status_waits{0};
  std::atomic<bool> rogue_failed{false}, abort_flood{false};
  std::thread flood([&] {
    auto must = [&](bool ok) {
      if (!ok) rogue_failed = true;
    };
    // Transitions of many worker ids, 10 each: replay tracks 8 workers (the real one and 7).
    const std::vector<float> a = plausible(ctx, 10);
    for (uint32_t w = 0; w < kFakeWorkers; ++w) {
      cimarl_msg_TransitionBatch t{};
      t.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
      t.fingerprint = ctx.identity.fingerprint;
      t.worker_id = 1000 + w;
      t.transitions = dds::borrow_rows(ctx.layout, a.data(), 10);
      must(write_until_taken(rogue.transitions, t, &transition_waits, &abort_flood));
      ++transitions_written;
    }
    // Requests: 10 of another batch size, 10 of more than a round (out of range); 20 from
    // one learner id (4 wait), 100 from as many learner ids (the queue holds 16).
    cimarl_msg_SampleRequest q{};
    q.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
    q.fingerprint = ctx.identity.fingerprint;
    for (int i = 0; i < 40 + static_cast<int>(kFakeLearners); ++i) {
      q.request_id = static_cast<uint64_t>(i) + 1;
      q.batch_size = i < 10 ? 65 : 64;
      q.n_batches = i >= 10 && i < 20 ? round + 1 : 1;
      q.learner_id = i < 40 ? 1 : 1000 + static_cast<uint32_t>(i - 40);
      must(write_until_taken(rogue.requests, q, nullptr, &abort_flood));
    }
    // Progress of 30 worker processes (the learner's table holds 8).
    for (uint32_t i = 0; i < 30; ++i) {
      must(write_until_taken(rogue.progress, rogue_progress(ctx, 100 + i, 4242), nullptr,
                             &abort_flood));
    }
    // Statuses, each of its own instance (none replaces another in a reader's history):
    // 30 worker processes (telemetry: no table of the learner's), 5 learners and 6 replays
    // with an insert budget (one with the real replay's id), then many instances of no use.
    for (uint64_t i = 0; i < 30; ++i) {
      must(write_until_taken(rogue.status, rogue_status(ctx, "worker", 100 + i, 4242, 0),
                             &status_waits, &abort_flood));
    }
    for (uint64_t i = 0; i < 5; ++i) {
      must(write_until_taken(rogue.status,
                             rogue_status(ctx, "learner", 300 + i, 4242, kRogueBudget),
                             &status_waits, &abort_flood));
    }
    for (uint64_t i = 0; i < 6; ++i) {
      must(write_until_taken(rogue.status,
                             rogue_status(ctx, "replay", i == 0 ? 0 : 200 + i, 4242, kRogueBudget),
                             &status_waits, &abort_flood));
    }
    for (uint64_t i = 0; i < 100; ++i) {  // past the readers' 64 instances: refused by DDS
      if (rogue.status.write(rogue_status(ctx, "launcher", 1000 + i, 4242, 0)) !=
          dds::WriteResult::kWritten) {
        ++status_waits;
      }
    }
    // Batches for the real learner with a batch index no replay sends.
    const std::vector<float> b = plausible(ctx, 64);
    for (uint32_t i = 0; i < 5; ++i) {
      cimarl_msg_SampleBatch s{};
      s.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
      s.fingerprint = ctx.identity.fingerprint;
      s.learner_id = kLearnerId;
      s.batch_index = 1000 + i;
      s.transitions = dds::borrow_rows(ctx.layout, b.data(), 64);
      must(write_until_taken(rogue.batches, s, nullptr, &abort_flood));
    }
  });
  struct JoinAtExit {  // a failed assertion returns early: stop and join the flood first
    std::thread& thread;
    std::atomic<bool>& abort;
    ~JoinAtExit() {
      abort = true;
      if (thread.joinable()) thread.join();
    }
  } join_at_exit{flood, abort_flood};
  // Replay's reader holds 16 transitions: the rogue's 17th waits until replay takes.
  const double full_end = monotonic_seconds() + 10;
  while (transitions_written < 17 && transition_waits == 0 && monotonic_seconds() < full_end) {
    std::this_thread::sleep_for(milliseconds(1));
  }
  EXPECT_GE(transition_waits.load(), 1u);
  EXPECT_EQ(transitions_written.load(), 16);

  // 3. Replay alone takes the transitions and requests (still before the warm-up).
  const uint64_t requests_pushed = 20 + kFakeLearners;  // the rest are out of range
  // Each push adds one request or refuses one (itself, or the one it displaced).
  const uint64_t replay_over_limit =
      over_limit_before + (kFakeWorkers - 7) + requests_pushed - (16 - pending_before);
  auto replay_counts_in = [&] {
    const auto& d = replay.drops();
    return d.count_of(DropReason::kOverLimit) >= replay_over_limit &&
           d.count_of(DropReason::kOutOfRange) >= 20;
  };
  const double replay_end = monotonic_seconds() + 15;
  while (!replay_counts_in() && monotonic_seconds() < replay_end) poll_replay();
  const double hold_end = monotonic_seconds() + 0.2;  // nothing more arrives: counts stay exact
  while (monotonic_seconds() < hold_end) poll_replay();
  EXPECT_EQ(replay.drops().count_of(DropReason::kOverLimit), replay_over_limit)
      << describe(replay.drops());
  EXPECT_EQ(replay.drops().count_of(DropReason::kOutOfRange), 20u) << describe(replay.drops());
  EXPECT_EQ(replay.drops().total(), replay_over_limit + 20);
  EXPECT_EQ(replay.counters().tracked_workers, 8u);
  EXPECT_EQ(replay.counters().pending_requests, 16u);
  EXPECT_LE(replay.counters().request_learners, 16u);
  EXPECT_EQ(replay.counters().transitions_stored, real_published + 7 * 10);
  EXPECT_EQ(replay.counters().batches_served, 0u);

  // 4. Everyone again: training starts and goes on; the learner's and the worker's counts.
  const int64_t updates_at_flood = learner.counters().updates;
  auto learner_counts_in = [&] {
    const auto& d = learner.drops();
    return d.count_of(DropReason::kOverLimit) >= 23 && d.count_of(DropReason::kOutOfRange) >= 5;
  };
  EXPECT_TRUE(drive_until(
      [&] {
        return learner_counts_in() && !rogue_failed &&
               learner.counters().updates >= updates_at_flood + 30;
      },
      20))
      << "updates " << learner.counters().updates << "; learner " << describe(learner.drops())
      << "; worker " << describe(worker.drops());
  flood.join();
  EXPECT_FALSE(rogue_failed);
  EXPECT_GE(status_waits.load(), 1u);  // the status readers hold at most 64 instances
  // Weights with a version no learner reaches, each taken before the next replaces it.
  const std::vector<float> params(static_cast<size_t>(learner.algorithm().policy().num_params()),
                                  0.1f);
  for (uint64_t i = 0; i < 3; ++i) {
    const cimarl_msg_PolicyWeights w =
        dds::borrow_policy_weights(ctx.identity.run_id, ctx.identity.fingerprint,
                                   dds::kMaxCount + i, params.data(), params.size());
    ASSERT_TRUE(write_until_taken(rogue.weights, w));
    ASSERT_TRUE(rogue.weights.wait_for_acks(seconds(2)));
    worker.poll(std::chrono::nanoseconds(0), never);
  }
  drive_until([] { return false; }, 0.5);  // nothing more arrives: the counts stay exact

  EXPECT_EQ(learner.drops().count_of(DropReason::kOverLimit), 23u) << describe(learner.drops());
  EXPECT_EQ(learner.drops().count_of(DropReason::kOutOfRange), 5u) << describe(learner.drops());
  EXPECT_EQ(learner.drops().total(), 28u) << describe(learner.drops());
  EXPECT_EQ(learner.counters().worker_reports, 8u);
  EXPECT_EQ(worker.drops().count_of(DropReason::kOutOfRange), 3u) << describe(worker.drops());
  EXPECT_EQ(worker.drops().total(), 3u) << describe(worker.drops());
  EXPECT_TRUE(worker.counters().has_budget);  // replay's, from cimarl/insert_budget
  EXPECT_NE(worker.counters().insert_budget, kRogueBudget);
  EXPECT_LT(worker.counters().policy_version, dds::kMaxCount);
  EXPECT_EQ(most_pending, 16u);  // reached, never passed
  EXPECT_EQ(replay.counters().tracked_workers, 8u);
  EXPECT_GE(replay.drops().count_of(DropReason::kOverLimit), replay_over_limit);

  // Training went on: the real worker's transitions are all stored, in sequence, and the
  // learner's updates advanced; the floods took no memory to speak of.
  std::atomic<bool> stop{false};
  ASSERT_TRUE(worker.flush(stop));
  const double drain_end = monotonic_seconds() + 5;
  while (replay.counters().transitions_stored < worker.counters().transitions_published + 70 &&
         monotonic_seconds() < drain_end) {
    poll_replay();
  }
  EXPECT_EQ(replay.counters().transitions_stored, worker.counters().transitions_published + 70);
  EXPECT_EQ(replay.counters().transition_gaps, 0u);
  EXPECT_GE(learner.counters().updates, updates_at_flood + 30);
  for (const float p : learner.algorithm().policy().block()) ASSERT_TRUE(std::isfinite(p));
  EXPECT_LT(resident_kb() - rss_before_kb, 64 * 1024);
}

// The worker takes its budget from cimarl/insert_budget (replay's topic), the latest one,
// after the identity check; another run's budget is dropped as foreign_run.
TEST(SystemRogueFlood, TheBudgetComesFromTheInsertBudgetTopic) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  cfg.mutable_dds()->set_run_id(test_run_id("insert_budget"));
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = test_domain(14);
  po.max_participants = 8;
  dds::Participant worker_participant(po);
  dds::Participant replay_participant(po);
  RolloutService worker(ctx, worker_participant, {});
  dds::Writer<cimarl_msg_InsertBudget> budget(replay_participant);
  ASSERT_TRUE(budget.wait_for_readers(1, seconds(5)));
  std::atomic<bool> never{false};
  auto send = [&](const char* run_id, uint64_t value) {
    cimarl_msg_InsertBudget b{};
    b.run_id = const_cast<char*>(run_id);
    b.fingerprint = ctx.identity.fingerprint;
    b.budget = value;
    ASSERT_EQ(budget.write(b), dds::WriteResult::kWritten);
    ASSERT_TRUE(budget.wait_for_acks(seconds(2)));
  };
  send("another-run", 555);
  // KEEP_LAST 1 on a keyless topic: taken before the next replaces it.
  const double end0 = monotonic_seconds() + 5;
  while (worker.drops().total() == 0 && monotonic_seconds() < end0) {
    worker.poll(milliseconds(5), never);
  }
  EXPECT_FALSE(worker.counters().has_budget);
  send(ctx.identity.run_id.c_str(), 777);
  const double end = monotonic_seconds() + 5;
  while (worker.counters().insert_budget != 777 && monotonic_seconds() < end) {
    worker.poll(milliseconds(5), never);
  }
  EXPECT_TRUE(worker.counters().has_budget);
  EXPECT_EQ(worker.counters().insert_budget, 777u);
  send(ctx.identity.run_id.c_str(), 778);
  const double end2 = monotonic_seconds() + 5;
  while (worker.counters().insert_budget != 778 && monotonic_seconds() < end2) {
    worker.poll(milliseconds(5), never);
  }
  EXPECT_EQ(worker.counters().insert_budget, 778u);
  EXPECT_EQ(worker.drops().count_of(DropReason::kForeignRun), 1u) << describe(worker.drops());
  EXPECT_EQ(worker.drops().total(), 1u) << describe(worker.drops());
}

// `cimarl launch` keeps at most limits.max_status_sources statuses and writes every refusal
// into status.jsonl: a rogue's statuses of 10 fake worker processes (3 more fit beside the
// real replay, learner and worker), 4 of role learner with an insert budget (which no one
// takes from a Status), and all counts by reason under `dropped`.
TEST(SystemRogueFlood, LaunchCountsRefusalsInStatusJsonl) {
  const std::string run = temp_dir("rogue_flood_launch");
  const std::string run_id = test_run_id("rogue_flood_launch");
  const int domain = test_domain(13);
  LaunchProcess launch(
      launch_argv(run, domain, 1,
                  {"--episodes", "10000000", "--eval-episodes", "10", "--run-id", run_id, "--set",
                   "limits.max_status_sources=6", "--set", "dds.status_period_ms=100"}),
      run + "/launch.out");
  const std::string status_path = run + "/status.jsonl";
  ASSERT_TRUE(wait_until(
      [&] {
        const json s = last_json_line(status_path);
        return !s.is_null() && s["updates"].get<int64_t>() > 0;
      },
      seconds(40)))
      << last_json_line(status_path);
  const json before = last_json_line(status_path);
  for (const auto& [reason, n] : before["dropped"].items()) {
    ASSERT_EQ(n.get<int64_t>(), 0) << reason;
  }

  config::ExperimentConfig cfg =
      load_config_file(std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt");
  cfg.mutable_dds()->set_run_id(run_id);
  const ServiceContext ctx = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.max_participants = 8;
  dds::Participant rogue_participant(po);
  dds::Writer<cimarl_msg_Status> status(rogue_participant, Rogue::options());
  ASSERT_TRUE(status.wait_for_readers(2, seconds(10)));  // launcher, learner
  for (uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(write_until_taken(status, rogue_status(ctx, "worker", 100 + i, 4242, 0)));
  }
  for (uint64_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(
        write_until_taken(status, rogue_status(ctx, "learner", 300 + i, 4242, kRogueBudget)));
  }
  // 7 + 4 statuses refused by launch (6 sources).
  auto dropped = [&](const char* reason) -> int64_t {
    const json s = last_json_line(status_path);
    return s.is_null() ? -1 : s["dropped"][reason].get<int64_t>();
  };
  EXPECT_TRUE(wait_until([&] { return dropped("over_limit") >= 11; }, seconds(15)))
      << last_json_line(status_path);
  std::this_thread::sleep_for(milliseconds(1500));  // a further line: the counts stay exact
  EXPECT_EQ(dropped("over_limit"), 11);
  ASSERT_EQ(kill(launch.pid(), SIGTERM), 0);
  EXPECT_EQ(launch.wait_exit(seconds(60)), 130);
  const json last = last_json_line(status_path);
  ASSERT_FALSE(last.is_null());
  EXPECT_GT(last["updates"].get<int64_t>(), before["updates"].get<int64_t>());
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
  EXPECT_EQ(last["dropped"]["over_limit"].get<int64_t>(), 11) << last;
  for (const char* reason : {"foreign_run", "fingerprint_mismatch", "bad_size", "non_finite",
                             "bad_checksum", "out_of_range", "older_wire"}) {
    EXPECT_EQ(last["dropped"][reason].get<int64_t>(), 0) << reason;
  }
}

}  // namespace
}  // namespace cimarl
