// The Supervisor of `cimarl launch` on its own, with shell children: the restart policy
// (delays doubling within the window, failures outside it forgotten), giving up, the
// watchdog's bounds, and stops that end in their bound. Times are passed in, so the rules are
// checked at chosen instants; only the children's exits are waited for.
#include "distributed/supervisor.h"

#include <sys/wait.h>
#include <unistd.h>
#include <csignal>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

TEST(RestartRecord, DelaysDoubleUpToTheLongestThenItGivesUp) {
  const RestartPolicy policy{/*max_restarts=*/4, /*window_s=*/60, /*delay_s=*/0.5,
                             /*delay_max_s=*/3};
  RestartRecord r;
  EXPECT_EQ(r.fail(policy, 10), 0.5);
  EXPECT_EQ(r.fail(policy, 11), 1.0);
  EXPECT_EQ(r.fail(policy, 12), 2.0);
  EXPECT_EQ(r.fail(policy, 13), 3.0);  // 4 capped at delay_max_s
  EXPECT_EQ(r.failures(), 4);
  EXPECT_EQ(r.fail(policy, 14), std::nullopt);  // the 5th within 60 s: more than 4 restarts
  EXPECT_EQ(r.failures(), 5);
}

TEST(RestartRecord, FailuresOutsideTheWindowAreForgotten) {
  const RestartPolicy policy{/*max_restarts=*/1, /*window_s=*/60, /*delay_s=*/0.5,
                             /*delay_max_s=*/10};
  RestartRecord r;
  EXPECT_EQ(r.fail(policy, 0), 0.5);
  // 61 s later the first no longer counts: one failure in the window, the first delay again.
  EXPECT_EQ(r.fail(policy, 61), 0.5);
  EXPECT_EQ(r.failures(), 1);
  EXPECT_EQ(r.fail(policy, 62), std::nullopt);  // two within 60 s, max_restarts 1
}

TEST(RestartRecord, NoRestartsAllowedGivesUpAtTheFirstFailure) {
  RestartRecord r;
  EXPECT_EQ(r.fail(RestartPolicy{0, 60, 0.5, 10}, 5), std::nullopt);
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("cimarl_supervisor_test_" + std::to_string(::getpid())))
               .string();
    fs::remove_all(dir_);
    make_dirs(dir_);
    options_.log_dir = dir_;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A supervisor whose child `name` runs `/bin/sh -c scripts_[name]`, each start noted.
  Supervisor make() {
    return Supervisor(options_, [this](const SupervisedChild& c) {
      starts_[c.name].push_back(c.restarts);
      return std::vector<std::string>{"/bin/sh", "-c", scripts_.at(c.name)};
    });
  }
  // Supervises (real time) until `done` holds; false if it did not within a generous bound.
  static bool supervise_until(Supervisor& s, const std::function<bool()>& done) {
    const double deadline = now_s() + 60;
    while (!done()) {
      if (now_s() > deadline) return false;
      s.supervise(now_s());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  // Reaps (at the fixed time `at`) until `c` has ended: the watchdog's rules at chosen times.
  static bool reaped_at(Supervisor& s, const SupervisedChild& c, double at) {
    const double deadline = now_s() + 60;
    while (c.running) {
      if (now_s() > deadline) return false;
      s.supervise(at);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  SupervisorOptions options_;
  std::map<std::string, std::string> scripts_;
  std::map<std::string, std::vector<int>> starts_;
  std::string dir_;
};

TEST_F(SupervisorTest, GivesUpOnAChildThatKeepsFailingAndNamesHowItEnded) {
  options_.restart = {/*max_restarts=*/2, /*window_s=*/600, /*delay_s=*/0.01,
                      /*delay_max_s=*/0.04};
  scripts_["learner"] = "echo 'learner: no intact checkpoint' >&2; exit 2";
  scripts_["replay"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& learner = s.add("learner", "learner");
  SupervisedChild& replay = s.add("replay", "replay");
  int changes = 0;
  s.on_change([&] { ++changes; });
  s.start_all(now_s());
  ASSERT_TRUE(supervise_until(s, [&] { return s.given_up() != nullptr; }));
  EXPECT_EQ(s.given_up(), &learner);
  // Three starts (the first and two restarts), three failures within the window.
  EXPECT_EQ(starts_["learner"], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(learner.restarts, 2);
  EXPECT_EQ(learner.failures.failures(), 3);
  EXPECT_FALSE(learner.running);
  EXPECT_EQ(learner.last_exit, "exit code 2");
  EXPECT_EQ(s.last_log_line(learner), "learner: no intact checkpoint");
  EXPECT_EQ(s.log_path(learner), dir_ + "/learner.log");
  // The others are untouched; once given up nothing starts again.
  EXPECT_TRUE(replay.running);
  EXPECT_EQ(replay.restarts, 0);
  s.supervise(now_s() + 1000);
  EXPECT_EQ(starts_["learner"].size(), 3u);
  s.stop({&replay});
  EXPECT_FALSE(replay.running);
  EXPECT_EQ(replay.last_exit, "killed by signal 15");
  EXPECT_EQ(changes, 2 + 3 + 2 + 1);  // 2 starts, 3 learner ends, 2 restarts, the replay's end
}

TEST_F(SupervisorTest, RestartsAKilledChildAfterItsDelay) {
  options_.restart = {/*max_restarts=*/5, /*window_s=*/60, /*delay_s=*/30, /*delay_max_s=*/60};
  scripts_["worker0"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& w = s.add("worker0", "worker", 0);
  const double t0 = now_s();
  s.start_all(t0);
  const pid_t first = w.pid;
  ASSERT_EQ(kill(first, SIGKILL), 0);
  ASSERT_TRUE(reaped_at(s, w, t0 + 1));
  EXPECT_EQ(w.last_exit, "killed by signal 9");
  EXPECT_DOUBLE_EQ(w.restart_at_s, t0 + 1 + 30);
  s.supervise(t0 + 30);  // not yet due
  EXPECT_FALSE(w.running);
  s.supervise(t0 + 31);
  EXPECT_TRUE(w.running);
  EXPECT_NE(w.pid, first);
  EXPECT_EQ(w.restarts, 1);
  EXPECT_EQ(starts_["worker0"], (std::vector<int>{0, 1}));
  s.stop({&w});
  EXPECT_FALSE(w.running);
}

TEST_F(SupervisorTest, WatchdogKillsASilentChildAndRestartsIt) {
  options_.watchdog = {/*hang_timeout_s=*/2, /*busy_timeout_s=*/10};
  options_.restart.delay_s = options_.restart.delay_max_s = 0.5;
  scripts_["learner"] = "exec sleep 100";
  scripts_["replay"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& learner = s.add("learner", "learner");
  SupervisedChild& replay = s.add("replay", "replay");
  const double t0 = 1000;
  s.start_all(t0);
  // Before a first heartbeat the lenient bound holds.
  s.supervise(t0 + 5);
  EXPECT_TRUE(learner.killed_for.empty());
  s.heard(learner.pid, "learner", /*busy=*/false, t0 + 5);
  s.heard(replay.pid, "replay", false, t0 + 5);
  s.heard(learner.pid, "replay", false, t0 + 6.5);  // the wrong role: not its heartbeat
  s.supervise(t0 + 7);                              // 2 s silent: not over the bound
  EXPECT_TRUE(learner.running);
  EXPECT_TRUE(learner.killed_for.empty());
  s.heard(replay.pid, "replay", false, t0 + 7);
  const pid_t hung = learner.pid;
  ASSERT_TRUE(reaped_at(s, learner, t0 + 7.5));
  EXPECT_EQ(learner.killed_for, "hung: no status for 2.5 s (--hang-timeout 2 s)");
  EXPECT_EQ(learner.last_exit,
            "killed by signal 9 by launch: hung: no status for 2.5 s (--hang-timeout 2 s)");
  EXPECT_EQ(kill(hung, 0), -1);  // reaped, not left behind
  // The replay (heard at t0 + 7, silent 0.5 s) was not killed, and gets a whole bound again.
  EXPECT_TRUE(replay.running);
  EXPECT_DOUBLE_EQ(replay.heard_s, t0 + 7.5);
  s.supervise(t0 + 8);
  EXPECT_TRUE(learner.running);
  EXPECT_NE(learner.pid, hung);
  EXPECT_EQ(learner.restarts, 1);
  EXPECT_TRUE(learner.killed_for.empty());
  s.stop({&learner, &replay});
}

TEST_F(SupervisorTest, WatchdogAllowsTheBusyBoundWhileAChildSaysBusy) {
  options_.watchdog = {/*hang_timeout_s=*/2, /*busy_timeout_s=*/10};
  scripts_["replay"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& replay = s.add("replay", "replay");
  const double t0 = 1000;
  s.start_all(t0);
  s.heard(replay.pid, "replay", /*busy=*/true, t0 + 1);
  s.supervise(t0 + 9);  // 8 s silent while busy: within --busy-timeout
  EXPECT_TRUE(replay.killed_for.empty());
  ASSERT_TRUE(reaped_at(s, replay, t0 + 12));
  EXPECT_EQ(replay.killed_for, "hung: no status for 11.0 s (last said busy, --busy-timeout 10 s)");
  s.stop({&replay});
}

TEST_F(SupervisorTest, WatchdogBoundsAChildThatNeverReported) {
  options_.watchdog = {/*hang_timeout_s=*/2, /*busy_timeout_s=*/10};
  scripts_["worker0"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& w = s.add("worker0", "worker");
  s.start_all(0);
  ASSERT_TRUE(reaped_at(s, w, 10.5));
  EXPECT_EQ(w.killed_for, "hung: no status for 10.5 s (none since its start, --busy-timeout 10 s)");
  s.stop({&w});
}

TEST_F(SupervisorTest, NoWatchdogWithAZeroHangTimeout) {
  options_.watchdog = {/*hang_timeout_s=*/0, /*busy_timeout_s=*/10};
  scripts_["worker0"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& w = s.add("worker0", "worker");
  s.start_all(0);
  s.supervise(1e6);
  EXPECT_TRUE(w.running);
  EXPECT_TRUE(w.killed_for.empty());
  s.stop({&w});
}

TEST_F(SupervisorTest, StopKillsAChildThatIgnoresSigtermAfterTheGraceAndRestartsNothing) {
  options_.grace_s = 0.3;
  scripts_["learner"] = "trap '' TERM; echo ready; while :; do sleep 0.05; done";
  scripts_["worker0"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& learner = s.add("learner", "learner");
  SupervisedChild& w = s.add("worker0", "worker");
  s.start_all(now_s());
  // Its trap is set once it has said so in its log.
  ASSERT_TRUE(supervise_until(s, [&] { return s.last_log_line(learner) == "ready"; }));
  int waited = 0;
  s.stop({&learner, &w}, [&] { ++waited; });
  EXPECT_GT(waited, 0);
  EXPECT_FALSE(learner.running);
  EXPECT_FALSE(w.running);
  EXPECT_EQ(learner.last_exit, "killed by signal 9");
  EXPECT_EQ(w.last_exit, "killed by signal 15");
  EXPECT_TRUE(s.stopping());
  s.supervise(now_s() + 1000);
  EXPECT_FALSE(learner.running);
  EXPECT_FALSE(w.running);
  EXPECT_EQ(starts_["learner"].size(), 1u);
}

TEST_F(SupervisorTest, AChildThatEndsWhileOthersStopIsReapedWithoutRestart) {
  options_.grace_s = 5;
  scripts_["learner"] = "exec sleep 100";
  scripts_["worker0"] = "exec sleep 100";
  Supervisor s = make();
  SupervisedChild& learner = s.add("learner", "learner");
  SupervisedChild& w = s.add("worker0", "worker");
  s.start_all(now_s());
  s.signal({&learner}, SIGTERM);  // launch: the learner checkpoints while the workers stop
  s.stop({&w});
  ASSERT_TRUE(supervise_until(s, [&] { return !learner.running; }));
  EXPECT_EQ(learner.last_exit, "killed by signal 15");
  EXPECT_EQ(learner.restart_at_s, -1);
  EXPECT_EQ(starts_["learner"].size(), 1u);
}

}  // namespace
}  // namespace cimarl
