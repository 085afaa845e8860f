// `cimarl launch`'s watchdog: a child that stops reporting (here the learner, SIGSTOPped) is
// killed and restarted under the restart rules, with the reason in launch's log; and the
// bounds of --grace and --hang-timeout are checked before anything starts.
#include <sys/types.h>
#include <unistd.h>
#include <csignal>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/files.h"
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

TEST(SystemLaunchWatchdog, KillsAndRestartsAStoppedLearner) {
  const std::string run = temp_dir("launch_watchdog");
  const std::string status_path = run + "/status.jsonl";
  std::vector<std::string> args =
      launch_argv(run, test_domain(20), 1,
                  {"--episodes", "10000000", "--eval-episodes", "10", "--hang-timeout", "2",
                   "--busy-timeout", "4", "--restart-delay", "0.1"});
  for (const char* s : {"train.batch_size=128", "train.warmup_transitions=500",
                        "dds.checkpoint_period_s=1", "dds.status_period_ms=100"}) {
    args.emplace_back("--set");
    args.emplace_back(s);
  }
  LaunchProcess launch(args, run + "/launch.out");
  auto counter = [&](const char* key) -> int64_t {
    const json s = last_json_line(status_path);
    return s.is_null() ? -1 : s[key].get<int64_t>();
  };
  ASSERT_TRUE(wait_until([&] { return counter("updates") > 10; }, seconds(60)))
      << read_file(run + "/launch.out");

  const pid_t learner = read_json_file(run + "/children.json")["learner"].get<pid_t>();
  ASSERT_GT(learner, 0);
  ASSERT_EQ(kill(learner, SIGSTOP), 0);
  // Alive but silent: launch kills it (a stopped process still dies of SIGKILL) and starts
  // another learner, which resumes from its checkpoint and updates again.
  ASSERT_TRUE(wait_until(
      [&] {
        const json c = read_json_file(run + "/children.json");
        return !c.is_null() && c["learner"].get<pid_t>() > 0 &&
               c["learner"].get<pid_t>() != learner;
      },
      seconds(60)))
      << read_file(run + "/launch.out");
  EXPECT_TRUE(wait_until([&] { return counter("learner_restarts") == 1; }, seconds(30)));
  const int64_t updates = counter("updates");
  EXPECT_TRUE(wait_until([&] { return counter("updates") > updates; }, seconds(60)))
      << last_json_line(status_path);
  EXPECT_EQ(kill(learner, 0), -1);  // gone (reaped by launch), not left stopped
  const std::string out = read_file(run + "/launch.out");
  EXPECT_NE(out.find("learner (pid " + std::to_string(learner) + ") hung: no status for"),
            std::string::npos)
      << out;
  // The bound that applied: --hang-timeout, or --busy-timeout if it was stopped while saving
  // a checkpoint (one a second here).
  EXPECT_TRUE(out.find("--hang-timeout 2 s); SIGKILL") != std::string::npos ||
              out.find("last said busy, --busy-timeout 4 s); SIGKILL") != std::string::npos)
      << out;
  EXPECT_NE(out.find("died (killed by signal 9 by launch: hung"), std::string::npos) << out;
  EXPECT_EQ(counter("worker_restarts"), 0);
  EXPECT_EQ(counter("replay_restarts"), 0);

  ASSERT_EQ(kill(launch.pid(), SIGTERM), 0);
  EXPECT_EQ(launch.wait_exit(seconds(120)), 130) << read_file(run + "/launch.out");
  std::filesystem::remove_all(run);
}

// Refused while checking the flags, before any child starts: no run folder is made.
TEST(SystemLaunchWatchdog, RefusesAnUnboundedGraceAndAHangTimeoutOfAFewPeriods) {
  struct Refusal {
    std::vector<std::string> extra;
    std::string message;
  };
  const std::vector<Refusal> refusals = {
      {{"--grace", "100000"}, "--grace: 100000 is not allowed"},
      {{"--hang-timeout", "0.25", "--set", "dds.status_period_ms=100"},
       "--hang-timeout (0.25 s) must be above 3 status periods"},
      {{"--hang-timeout", "50", "--busy-timeout", "20"},
       "--busy-timeout (20) must be >= --hang-timeout (50)"},
  };
  for (const Refusal& r : refusals) {
    const std::string run = temp_dir("launch_watchdog_flags");
    std::filesystem::remove_all(run);
    LaunchProcess launch(launch_argv(run, test_domain(21), 1, r.extra), run + ".out");
    const int code = launch.wait_exit(seconds(60));
    const std::string out = read_file(run + ".out");
    EXPECT_NE(code, 0) << out;
    EXPECT_NE(out.find(r.message), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(run)) << out;
    std::filesystem::remove(run + ".out");
  }
}

}  // namespace
}  // namespace cimarl
