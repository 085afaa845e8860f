// launch's status board on its own: which process's counters a line carries, sums over
// worker processes (dead ones included), the limit on sources, transitions_published raised
// to what replay received of a killed worker, and status.jsonl's keys.
#include "distributed/status_board.h"

#include <unistd.h>

#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/files.h"
#include "replay/service_snapshot.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kMetrics = {"coverage", "distance"};

struct Status {
  cimarl_msg_Status msg{};
  std::string role;
  std::vector<double> metrics;
  Status(std::string r, uint64_t instance, int32_t pid) : role(std::move(r)) {
    msg.role = role.data();
    msg.instance_id = instance;
    msg.process_id = pid;
  }
  const cimarl_msg_Status& get() {
    msg.role = role.data();
    msg.episode_metrics._buffer = metrics.data();
    msg.episode_metrics._length = static_cast<uint32_t>(metrics.size());
    return msg;
  }
};

Status worker(uint64_t id, int32_t pid, uint64_t episodes, uint64_t published) {
  Status s("worker", id, pid);
  s.msg.episodes = episodes;
  s.msg.env_steps = episodes * 25;
  s.msg.transitions_published = published;
  return s;
}

uint64_t dropped(const StatusLine& line, const std::string& reason) {
  for (const auto& [name, n] : line.dropped) {
    if (name == reason) return n;
  }
  ADD_FAILURE() << "no reason " << reason;
  return 0;
}

class Board : public ::testing::Test {
 protected:
  StatusBoard board_{kMetrics, 16, {0, 1}};
  dds::DropCounter refusals_{"test launcher"};
  StatusLine line(double now_s) const { return board_.line(now_s, refusals_, 0, 0); }
};

TEST_F(Board, ALineNamesTheProcessesWhoseCountersItCarries) {
  StatusLine empty = line(0);
  EXPECT_EQ(empty.replay_counters_pid, -1);
  EXPECT_EQ(empty.learner_counters_pid, -1);
  EXPECT_EQ(empty.replay_status_age_s, -1);
  EXPECT_EQ(empty.transitions_stored, 0u);

  Status replay("replay", 0, 100);
  replay.msg.transitions_stored = 5000;
  replay.msg.replay_size = 4000;
  board_.record(replay.get(), 10, refusals_);
  Status learner("learner", 0, 200);
  learner.msg.updates = 30;
  learner.msg.policy_lag_p50 = 2;
  learner.msg.policy_lag_p90 = 5;
  learner.msg.policy_lag_max = 9;
  board_.record(learner.get(), 11, refusals_);
  StatusLine s = line(12);
  EXPECT_EQ(s.replay_counters_pid, 100);
  EXPECT_EQ(s.transitions_stored, 5000u);
  EXPECT_DOUBLE_EQ(s.replay_status_age_s, 2);
  EXPECT_EQ(s.learner_counters_pid, 200);
  EXPECT_EQ(s.updates, 30u);
  EXPECT_EQ(s.policy_lag.p90, 5u);

  // The replay is killed: its last counters stand, named as the dead one's, until its
  // successor reports; then the successor's (its snapshot's count) are the line's.
  s = line(20);
  EXPECT_EQ(s.replay_counters_pid, 100);
  EXPECT_DOUBLE_EQ(s.replay_status_age_s, 10);
  Status successor("replay", 0, 101);
  successor.msg.transitions_stored = 4500;
  board_.record(successor.get(), 21, refusals_);
  s = line(21.5);
  EXPECT_EQ(s.replay_counters_pid, 101);
  EXPECT_EQ(s.transitions_stored, 4500u);
  EXPECT_DOUBLE_EQ(s.replay_status_age_s, 0.5);
  EXPECT_EQ(board_.transitions_stored(), 4500u);
}

TEST_F(Board, WorkerCountersAreSummedOverEveryProcessMeansOverEachIdsLatest) {
  Status w0a = worker(0, 10, 40, 1000);
  w0a.msg.episode_return = 1;
  w0a.metrics = {1.0, 0.5};
  board_.record(w0a.get(), 1, refusals_);
  Status w1 = worker(1, 11, 20, 500);
  w1.msg.episode_return = 3;
  w1.metrics = {2.0, 0.25};
  board_.record(w1.get(), 2, refusals_);
  // Worker 0 restarted: its dead process's counts stay in the sums; the new one has run no
  // episode yet, so the means are worker 1's alone.
  Status w0b = worker(0, 12, 0, 0);
  board_.record(w0b.get(), 3, refusals_);
  StatusLine s = line(4);
  EXPECT_EQ(s.episodes, 60u);
  EXPECT_EQ(s.env_steps, 60u * 25);
  EXPECT_EQ(s.transitions_published, 1500u);
  EXPECT_EQ(board_.episodes(), 60u);
  EXPECT_DOUBLE_EQ(s.episode_return, 3);
  ASSERT_EQ(s.episode_metrics.size(), 2u);
  EXPECT_EQ(s.episode_metrics[0].first, "coverage");
  EXPECT_DOUBLE_EQ(s.episode_metrics[0].second, 2.0);
  EXPECT_DOUBLE_EQ(s.episode_metrics[1].second, 0.25);
  EXPECT_EQ(s.worker_counters_pids, (std::vector<int64_t>{10, 12, 11}));

  w0b.msg.episodes = 10;
  w0b.msg.episode_return = 5;
  w0b.metrics = {3.0, 0.75};
  board_.record(w0b.get(), 5, refusals_);
  s = line(6);
  EXPECT_EQ(s.episodes, 70u);
  EXPECT_DOUBLE_EQ(s.episode_return, 4);  // (5 + 3) / 2
  EXPECT_DOUBLE_EQ(s.episode_metrics[0].second, 2.5);
}

TEST_F(Board, BusyStatusesAreNotKept) {
  Status replay("replay", 0, 100);
  replay.msg.transitions_stored = 10;
  board_.record(replay.get(), 1, refusals_);
  replay.msg.busy = true;  // sent before a restore: counters that are not the role's
  replay.msg.transitions_stored = 0;
  EXPECT_FALSE(board_.record(replay.get(), 2, refusals_));
  EXPECT_EQ(line(3).transitions_stored, 10u);
  EXPECT_EQ(board_.sources(), 1u);
}

TEST_F(Board, SourcesPastTheLimitAreRefusedAndCounted) {
  StatusBoard small(kMetrics, 2, {0});
  Status a = worker(0, 10, 1, 100), b = worker(0, 11, 2, 100), c = worker(7, 4242, 100, 100);
  EXPECT_TRUE(small.record(a.get(), 1, refusals_));
  EXPECT_TRUE(small.record(b.get(), 1, refusals_));
  EXPECT_FALSE(small.record(c.get(), 1, refusals_));
  EXPECT_TRUE(small.record(a.get(), 2, refusals_));  // a known source is updated
  EXPECT_EQ(small.sources(), 2u);
  EXPECT_EQ(refusals_.count_of(dds::DropReason::kOverLimit), 1u);
  const StatusLine s = small.line(3, refusals_, 0, 0);
  EXPECT_EQ(s.episodes, 3u);  // the sums stay exact: nothing was evicted
  EXPECT_EQ(dropped(s, "over_limit"), 1u);
}

TEST_F(Board, DropsAndSecurityRefusalsAreSummedWithLaunchsOwn) {
  Status replay("replay", 0, 100);
  replay.msg.dropped_bad_size = 2;
  replay.msg.dropped_over_limit = 1;
  replay.msg.security_handshakes_refused = 3;
  board_.record(replay.get(), 1, refusals_);
  Status w = worker(0, 10, 0, 0);
  w.msg.dropped_bad_size = 5;
  w.msg.security_permissions_refused = 4;
  board_.record(w.get(), 1, refusals_);
  refusals_.count(dds::DropReason::kBadSize, "a test's own refusal");
  const StatusLine s = board_.line(2, refusals_, 10, 20);
  EXPECT_EQ(dropped(s, "bad_size"), 8u);
  EXPECT_EQ(dropped(s, "over_limit"), 1u);
  EXPECT_EQ(dropped(s, "foreign_run"), 0u);
  EXPECT_EQ(s.dropped.size(), std::size(kStatusDropFields));
  EXPECT_EQ(s.security_handshakes_refused, 13u);
  EXPECT_EQ(s.security_permissions_refused, 24u);
}

// Worker 0 said 300 transitions in its last status and was killed; replay had received 350
// of it by then. Its successor reports 100.
TEST_F(Board, PublishedCountsAKilledWorkersLastSendsFromWhatReplayReceived) {
  board_.set_replay_start(std::map<uint32_t, uint64_t>{});
  Status dead = worker(0, 10, 3, 300);
  board_.record(dead.get(), 1, refusals_);
  Status successor = worker(0, 11, 1, 100);
  board_.record(successor.get(), 2, refusals_);
  EXPECT_EQ(board_.transitions_published(), 400u);
  board_.replay_saw({{0, 350}});  // replay's report written before the successor sent any
  EXPECT_EQ(board_.transitions_published(), 400u);  // the statuses say more: they stand
  board_.replay_saw({{0, 450}});
  EXPECT_EQ(board_.transitions_published(), 450u);
  EXPECT_EQ(line(3).transitions_published, 450u);
  // Replay restarted from an older snapshot: its count fell back; the largest stands.
  board_.replay_saw({{0, 320}});
  EXPECT_EQ(board_.transitions_published(), 450u);
  // An id that is none of the launch's workers (here a test's own writer) is not counted.
  board_.replay_saw({{0, 450}, {1000, 200}});
  EXPECT_EQ(board_.transitions_published(), 450u);
}

TEST_F(Board, ReplayCountsAreTakenFromWhereTheReplayStarted) {
  // A continued run: the snapshot says replay had 1000 of worker 0 from the last launch.
  board_.set_replay_start(std::map<uint32_t, uint64_t>{{0, 1000}});
  Status w = worker(0, 10, 1, 150);
  board_.record(w.get(), 1, refusals_);
  board_.replay_saw({{0, 1120}});
  EXPECT_EQ(board_.transitions_published(), 150u);
  board_.replay_saw({{0, 1200}, {1, 900}});  // worker 1 never reported: 900 since the start
  EXPECT_EQ(board_.transitions_published(), 200u + 900u);
  // Not knowing where replay started, its counts are not used at all.
  board_.set_replay_start(std::nullopt);
  board_.replay_saw({{0, 5000}});
  EXPECT_EQ(board_.transitions_published(), 150u);
}

TEST_F(Board, JsonHasEveryKeyOfStatusJsonlAndTheProcessesNamed) {
  Status replay("replay", 0, 100);
  board_.record(replay.get(), 1, refusals_);
  Status learner("learner", 0, 200);
  board_.record(learner.get(), 1, refusals_);
  Status w = worker(0, 10, 4, 80);
  w.metrics = {1.5, 0.5};
  board_.record(w.get(), 1, refusals_);
  StatusLine s = line(2);
  s.time_s = 7.5;
  s.replay_pid = 100;
  s.learner_pid = -1;
  s.worker_pids = {10, -1};
  s.worker_restarts = 1;
  const nlohmann::json j = to_json(s);
  std::set<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.insert(key);
  const std::set<std::string> expected = {"time_s",
                                          "env_steps",
                                          "episodes",
                                          "transitions_published",
                                          "transitions_stored",
                                          "transition_gaps",
                                          "replay_size",
                                          "samples_served",
                                          "updates",
                                          "policy_version",
                                          "policy_lag",
                                          "learner_wait_fraction",
                                          "nonfinite",
                                          "episode_return",
                                          "episode_coverage",
                                          "episode_distance",
                                          "worker_restarts",
                                          "replay_restarts",
                                          "learner_restarts",
                                          "dropped",
                                          "security_refused",
                                          "pids",
                                          "status_age_s",
                                          "counters_from"};
  EXPECT_EQ(keys, expected) << j.dump();
  EXPECT_EQ(j["episodes"].get<uint64_t>(), 4u);
  EXPECT_DOUBLE_EQ(j["episode_coverage"].get<double>(), 1.5);
  EXPECT_EQ(j["policy_lag"].size(), 3u);
  EXPECT_TRUE(j["policy_lag"].contains("p50"));
  EXPECT_EQ(j["nonfinite"].size(), 3u);
  EXPECT_TRUE(j["nonfinite"].contains("gradients"));
  EXPECT_EQ(j["dropped"].size(), std::size(kStatusDropFields));
  EXPECT_TRUE(j["dropped"].contains("over_limit"));
  EXPECT_TRUE(j["security_refused"].contains("handshakes"));
  EXPECT_EQ(j["pids"]["replay"].get<int64_t>(), 100);
  EXPECT_EQ(j["pids"]["learner"].get<int64_t>(), -1);
  EXPECT_EQ(j["pids"]["workers"], nlohmann::json::parse("[10, -1]"));
  EXPECT_DOUBLE_EQ(j["status_age_s"]["replay"].get<double>(), 1);
  EXPECT_EQ(j["counters_from"]["replay"].get<int64_t>(), 100);
  EXPECT_EQ(j["counters_from"]["learner"].get<int64_t>(), 200);
  EXPECT_EQ(j["counters_from"]["workers"], nlohmann::json::parse("[10]"));
  EXPECT_DOUBLE_EQ(j["time_s"].get<double>(), 7.5);
  EXPECT_EQ(j["worker_restarts"].get<int>(), 1);
}

class ReplayFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("cimarl_status_board_test_" + std::to_string(::getpid())))
               .string();
    fs::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

TEST_F(ReplayFiles, WorkerReportIsReadIfWrittenSinceTheLaunchBegan) {
  const std::string path = dir_ + "/replay_workers.json";
  EXPECT_EQ(read_replay_worker_report(path, 0), std::nullopt);  // none yet
  // The shape distributed/replay_service.cc writes.
  write_file_atomic(
      path,
      "{\"time_unix_s\": 1000.5, \"transitions_stored\": 700, "
      "\"transitions_restored\": 0, \"transition_gaps\": 0, \"batches_served\": 3, "
      "\"dropped\": 0, \"workers\": [\n"
      "  {\"worker_id\": 0, \"batches\": 5, \"transitions\": 500, \"gaps\": 0, "
      "\"repeats\": 0, \"restarts\": 1, \"next_sequence\": 3, \"policy_version\": 2},\n"
      "  {\"worker_id\": 3, \"batches\": 2, \"transitions\": 200, \"gaps\": 0, "
      "\"repeats\": 0, \"restarts\": 0, \"next_sequence\": 2, \"policy_version\": 2}]}\n");
  const auto seen = read_replay_worker_report(path, 1000);
  ASSERT_TRUE(seen.has_value());
  EXPECT_EQ(*seen, (std::map<uint32_t, uint64_t>{{0, 500}, {3, 200}}));
  // One left by an earlier launch's replay is not this one's.
  EXPECT_EQ(read_replay_worker_report(path, 1001), std::nullopt);
  write_file_atomic(path, "{\"time_unix_s\": 2000, \"workers\": [{\"worker_id\": 0}]}");
  EXPECT_EQ(read_replay_worker_report(path, 0), std::nullopt);
}

TEST_F(ReplayFiles, SnapshotCountsAreWhatTheReplayRestores) {
  const std::string path = dir_ + "/replay_service.snapshot";
  const auto none = read_snapshot_worker_counts(path);
  ASSERT_TRUE(none.has_value());
  EXPECT_TRUE(none->empty());  // no snapshot: a replay starts from nothing

  const TransitionLayout layout{2, 3, 2};
  ReplayBuffer buffer(layout, 8);
  std::vector<float> row(layout.row_width(), 0.5f);
  buffer.add(row.data(), 1);
  SequenceState seq;
  seq.workers[0] = WorkerSequence{4, 4, 400, 0, 0, 0, 1};
  seq.workers[2] = WorkerSequence{2, 2, 120, 0, 0, 1, 1};
  write_file_atomic(
      path, encode_service_snapshot_head(seq, buffer) + std::string(buffer.serialized_rows()));
  const auto counts = read_snapshot_worker_counts(path);
  ASSERT_TRUE(counts.has_value());
  EXPECT_EQ(*counts, (std::map<uint32_t, uint64_t>{{0, 400}, {2, 120}}));

  write_file_atomic(path, "not a snapshot");
  EXPECT_EQ(read_snapshot_worker_counts(path), std::nullopt);  // unknown: counts not used
}

}  // namespace
}  // namespace cimarl
