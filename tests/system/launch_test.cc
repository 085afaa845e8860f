// `cimarl launch` with 2 workers over loopback, and the faults it must survive: SIGKILL of a
// worker (restarted, training goes on), of replay (the learner waits, replay restarts from
// its snapshot), of the learner (resumes from its checkpoint with the same update count and
// weight version). Assertions are on the counters launch writes to status.jsonl.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>
#include <csignal>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/files.h"
#include "distributed/service_context.h"
#include "learner/checkpoint.h"
#include "replay/service_snapshot.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using nlohmann::json;
using std::chrono::seconds;
using system_testing::last_json_line;
using system_testing::launch_argv;
using system_testing::LaunchProcess;
using system_testing::read_json_file;
using system_testing::temp_dir;
using system_testing::test_domain;
using system_testing::wait_until;

// The transitions a replay_service.snapshot holds (its buffer's header).
int64_t snapshot_total_added(const std::string& path) {
  return decode_service_snapshot_head(read_file(path), path).buffer.total_added;
}

TEST(SystemLaunch, SurvivesKilledWorkerReplayAndLearner) {
  const std::string run = temp_dir("launch");
  const std::string status_path = run + "/status.jsonl";
  const std::vector<std::string> sets = {
      "train.batch_size=128",       "train.warmup_transitions=500",
      "replay.snapshot_period_s=1", "dds.checkpoint_period_s=1",
      "dds.status_period_ms=100",   "train.checkpoint_every_episodes=100000"};
  std::vector<std::string> args =
      launch_argv(run, test_domain(2), 2, {"--episodes", "10000000", "--eval-episodes", "50"});
  for (const auto& s : sets) {
    args.emplace_back("--set");
    args.push_back(s);
  }
  LaunchProcess launch(args, run + "/launch.out");
  auto status = [&] { return last_json_line(status_path); };
  auto counter = [&](const char* key) -> int64_t {
    const json s = status();
    return s.is_null() ? -1 : s[key].get<int64_t>();
  };

  // Training starts.
  ASSERT_TRUE(wait_until([&] { return counter("updates") > 20; }, seconds(40)))
      << "no updates; last status " << status();
  EXPECT_EQ(counter("transition_gaps"), 0);

  // 1. A worker dies: launch restarts it fresh, env steps keep rising.
  {
    const json children = read_json_file(run + "/children.json");
    const pid_t worker = children["workers"][0].get<pid_t>();
    const int64_t steps = counter("env_steps");
    ASSERT_EQ(kill(worker, SIGKILL), 0);
    EXPECT_TRUE(wait_until([&] { return counter("worker_restarts") == 1; }, seconds(10)))
        << status();
    EXPECT_TRUE(wait_until([&] { return counter("env_steps") > steps + 3000; }, seconds(30)))
        << status();
    EXPECT_EQ(counter("worker_restarts"), 1);
  }

  // 2. Replay dies: the learner waits (does not crash), replay restarts from its snapshot.
  {
    const json children = read_json_file(run + "/children.json");
    const pid_t replay = children["replay"].get<pid_t>();
    const pid_t learner = children["learner"].get<pid_t>();
    ASSERT_EQ(kill(replay, SIGKILL), 0);
    // Nothing writes the snapshot now: it is what the restart will restore.
    const int64_t in_snapshot = snapshot_total_added(run + "/replay_service.snapshot");
    EXPECT_GT(in_snapshot, 0);
    EXPECT_TRUE(wait_until([&] { return counter("replay_restarts") == 1; }, seconds(10)))
        << status();
    const int64_t updates = counter("updates");
    // The restarted replay counts from the snapshot and serves again: updates go on.
    EXPECT_TRUE(wait_until(
        [&] {
          const json s = status();
          return !s.is_null() && s["pids"]["replay"].get<pid_t>() != replay &&
                 s["transitions_stored"].get<int64_t>() > in_snapshot &&
                 s["updates"].get<int64_t>() > updates + 10;
        },
        seconds(60)))
        << status();
    std::ifstream lines(status_path);
    std::string line;
    const pid_t new_replay = read_json_file(run + "/children.json")["replay"].get<pid_t>();
    int from_new_replay = 0;
    while (std::getline(lines, line)) {
      const json s = json::parse(line);
      // The lines that carry the new replay's counters (before, the dead one's stood).
      if (s["counters_from"]["replay"].get<pid_t>() == new_replay) {
        EXPECT_GE(s["transitions_stored"].get<int64_t>(), in_snapshot) << line;
        ++from_new_replay;
      }
    }
    EXPECT_GT(from_new_replay, 0);
    EXPECT_EQ(read_json_file(run + "/children.json")["learner"].get<pid_t>(), learner);
    EXPECT_EQ(counter("learner_restarts"), 0);
    // The counters are the new replay's, received within the last status periods.
    EXPECT_TRUE(wait_until(
        [&] {
          const json s = status();
          if (s.is_null()) return false;
          const double age = s["status_age_s"]["replay"].get<double>();
          return age >= 0.0 && age < 10.0;
        },
        seconds(10)))
        << status();
  }

  // 3. The learner dies: the restart resumes from the latest checkpoint exactly.
  {
    const pid_t learner = read_json_file(run + "/children.json")["learner"].get<pid_t>();
    ASSERT_EQ(kill(learner, SIGKILL), 0);
    std::string used;
    const proto::Checkpoint ckpt = read_latest_checkpoint(run, &used);
    EXPECT_TRUE(wait_until([&] { return counter("learner_restarts") == 1; }, seconds(10)))
        << status();
    json resume;
    EXPECT_TRUE(wait_until(
        [&] {
          resume = read_json_file(run + "/learner_resume.json");
          return !resume.is_null();
        },
        seconds(20)));
    ASSERT_FALSE(resume.is_null());
    EXPECT_EQ(resume["checkpoint"].get<std::string>(), used);
    EXPECT_EQ(resume["updates"].get<int64_t>(), ckpt.learner().updates());
    EXPECT_EQ(resume["policy_version"].get<uint64_t>(), ckpt.learner().policy_version());
    EXPECT_TRUE(
        wait_until([&] { return counter("updates") > ckpt.learner().updates() + 10; }, seconds(60)))
        << status();
  }

  // A clean stop: SIGTERM, every child ends, the final evaluation is the last line.
  ASSERT_EQ(kill(launch.pid(), SIGTERM), 0);
  EXPECT_EQ(launch.wait_exit(seconds(60)), 130);
  std::ifstream out(run + "/launch.out");
  std::string line, last;
  while (std::getline(out, line)) {
    if (!line.empty()) last = line;
  }
  const json eval = json::parse(last, nullptr, false);
  ASSERT_FALSE(eval.is_discarded()) << last;
  EXPECT_EQ(eval["episodes"].get<int>(), 50);
  EXPECT_TRUE(eval.contains("coverage_mean"));
  const json children = read_json_file(run + "/children.json");
  EXPECT_EQ(children["replay"].get<int>(), -1);
  EXPECT_EQ(children["learner"].get<int>(), -1);
  std::filesystem::remove_all(run);
}

// A learner that cannot start (every checkpoint in --out damaged) is restarted with a
// growing delay, given up after --max-restarts failures within the window, and the run stops
// on its own with exit code 3 and a message naming the role and its last log line.
TEST(SystemLaunch, GivesUpOnALearnerThatCannotStart) {
  const std::string run = temp_dir("launch_giveup");
  make_dirs(checkpoint_dir(run));
  write_file_atomic(checkpoint_path(run, 100), "not a checkpoint");
  const std::vector<std::string> args =
      launch_argv(run, test_domain(5), 1,
                  {"--max-restarts", "2", "--restart-window", "600", "--restart-delay", "0.1",
                   "--restart-delay-max", "0.4"});
  LaunchProcess launch(args, run + "/launch.out");
  // Three starts, 0.1 s + 0.2 s apart, then the stop: seconds; the bound is for a loaded host.
  const int code = launch.wait_exit(seconds(120));
  const std::string out = read_file(run + "/launch.out");
  ASSERT_EQ(code, 3) << out;
  EXPECT_NE(out.find("learner failed 3 times within 600 s"), std::string::npos) << out;
  EXPECT_NE(out.find("no intact checkpoint"), std::string::npos) << out;  // its last log line
  size_t starts = 0;
  for (size_t at = out.find("started learner"); at != std::string::npos;
       at = out.find("started learner", at + 1)) {
    ++starts;
  }
  EXPECT_EQ(starts, 3u) << out;
  const json last = last_json_line(run + "/status.jsonl");
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["learner_restarts"].get<int>(), 2);
  EXPECT_EQ(last["replay_restarts"].get<int>(), 0);
  const json children = read_json_file(run + "/children.json");
  EXPECT_EQ(children["replay"].get<int>(), -1);
  EXPECT_EQ(children["learner"].get<int>(), -1);
  EXPECT_EQ(children["workers"][0].get<int>(), -1);
  std::filesystem::remove_all(run);
}

// A launch continues a run of its own experiment in --out, but refuses one of another (its
// learner would resume the other's checkpoints) and a folder another process holds, before
// any child starts; --overwrite moves the other run aside.
TEST(SystemLaunch, RefusesAFolderOfAnotherExperimentOrInUse) {
  const std::string run = temp_dir("launch_foreign");
  write_file_atomic(run + "/config.pbtxt", read_file(std::string(CIMARL_SOURCE_DIR) +
                                                     "/configs/cimaddpg_sparse_spread.pbtxt"));
  const std::vector<std::string> args = launch_argv(run, test_domain(8), 1, {});
  {
    LaunchProcess launch(args, run + ".out");
    EXPECT_EQ(launch.wait_exit(seconds(60)), 2);
  }
  std::string out = read_file(run + ".out");
  EXPECT_NE(out.find(run + ": holds a run of another experiment (" + run +
                     "/config.pbtxt: algorithm cimaddpg)"),
            std::string::npos)
      << out;
  EXPECT_FALSE(std::filesystem::exists(run + "/logs")) << "a child was started";

  std::filesystem::remove(run + "/config.pbtxt");
  const int fd = ::open((run + "/run.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  {
    LaunchProcess launch(args, run + ".out");
    EXPECT_EQ(launch.wait_exit(seconds(60)), 2);
  }
  ::close(fd);
  out = read_file(run + ".out");
  EXPECT_NE(out.find(run + ": in use by another run"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(run + "/logs")) << "a child was started";
  std::filesystem::remove_all(run);
  std::filesystem::remove(run + ".out");
}

// `launch --episodes 5` ran 704 episodes (the workers ran on while the count reached the
// launcher): each worker now steps its share and stops, so the run has exactly 5.
TEST(SystemLaunch, StopsAtTheEpisodesAskedFor) {
  const std::string run = temp_dir("launch_episodes");
  const std::vector<std::string> args =
      launch_argv(run, test_domain(9), 2,
                  {"--episodes", "5", "--eval-episodes", "5", "--set", "dds.status_period_ms=50"});
  LaunchProcess launch(args, run + ".out");
  ASSERT_EQ(launch.wait_exit(seconds(120)), 0) << read_file(run + ".out");
  const json last = last_json_line(run + "/status.jsonl");
  EXPECT_EQ(last["episodes"].get<int64_t>(), 5) << last;
  EXPECT_NE(read_file(run + ".out").find(": 5 episodes,"), std::string::npos)
      << read_file(run + ".out");
  std::filesystem::remove_all(run);
  std::filesystem::remove(run + ".out");
}

// A worker killed between two statuses had sent transitions its last status does not count;
// launch counts them from what replay received of it, so at the end of a run without loss
// every stored transition is a published one (before, thousands short: the worker never
// pauses here, replay.max_unserved_rounds=0). Each line names the processes whose counters
// it carries.
TEST(SystemLaunch, CountsAKilledWorkersLastSendsAsPublished) {
  const std::string run = temp_dir("launch_killed_worker");
  const std::string status_path = run + "/status.jsonl";
  const std::vector<std::string> args =
      launch_argv(run, test_domain(10), 1,
                  {"--episodes", "10000000", "--eval-episodes", "5", "--restart-delay", "0.1",
                   "--set", "dds.status_period_ms=200", "--set", "train.warmup_transitions=500",
                   "--set", "replay.max_unserved_rounds=0"});
  LaunchProcess launch(args, run + "/launch.out");
  auto counter = [&](const char* key) -> int64_t {
    const json s = last_json_line(status_path);
    return s.is_null() ? -1 : s[key].get<int64_t>();
  };
  ASSERT_TRUE(wait_until([&] { return counter("transitions_stored") > 2000; }, seconds(60)))
      << read_file(run + "/launch.out");
  const json children = read_json_file(run + "/children.json");
  const pid_t worker = children["workers"][0].get<pid_t>();
  const pid_t replay = children["replay"].get<pid_t>();
  const pid_t learner = children["learner"].get<pid_t>();
  ASSERT_EQ(kill(worker, SIGKILL), 0);
  ASSERT_TRUE(wait_until([&] { return counter("worker_restarts") == 1; }, seconds(30)));
  const int64_t stored = counter("transitions_stored");
  ASSERT_TRUE(
      wait_until([&] { return counter("transitions_stored") > stored + 1000; }, seconds(60)))
      << last_json_line(status_path);
  const pid_t successor = read_json_file(run + "/children.json")["workers"][0].get<pid_t>();
  ASSERT_EQ(kill(launch.pid(), SIGTERM), 0);
  ASSERT_EQ(launch.wait_exit(seconds(90)), 130) << read_file(run + "/launch.out");
  const json last = last_json_line(status_path);
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["transition_gaps"].get<int64_t>(), 0) << last;
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
  EXPECT_EQ(last["counters_from"]["replay"].get<pid_t>(), replay) << last;
  EXPECT_EQ(last["counters_from"]["learner"].get<pid_t>(), learner) << last;
  // Both worker processes' counters are in the sums.
  std::vector<pid_t> summed = last["counters_from"]["workers"].get<std::vector<pid_t>>();
  std::sort(summed.begin(), summed.end());
  std::vector<pid_t> both = {worker, successor};
  std::sort(both.begin(), both.end());
  EXPECT_EQ(summed, both) << last;
  std::filesystem::remove_all(run);
}

// The generated run id is not only the time and pid (both guessable): two made in the same
// second by the same process differ in 16 random hex digits at the end.
TEST(SystemLaunch, GeneratedRunIdsCarryRandomness) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  const std::string a = generate_run_id(cfg), b = generate_run_id(cfg);
  EXPECT_NE(a, b);
  const std::string pid = "-" + std::to_string(::getpid()) + "-";
  ASSERT_NE(a.find(pid), std::string::npos) << a;
  const std::string tail = a.substr(a.find(pid) + pid.size());
  EXPECT_EQ(tail.size(), 16u) << a;
  EXPECT_EQ(tail.find_first_not_of("0123456789abcdef"), std::string::npos) << a;
}

}  // namespace
}  // namespace cimarl
