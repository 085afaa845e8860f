// `cimarl launch` with train.actor_lr=1e30: the learner's skipped steps show in status.jsonl
// ("nonfinite") and are named in its log, and its checkpoint holds finite weights (the
// launched learner counts as `cimarl train` does; tests/cli/nonfinite_cli_test.cc checks the
// metrics.csv columns). The run then stalls: the huge but finite actors act with NaN, replay
// drops those transitions as non_finite and the learner waits; status.jsonl shows that too.
#include <csignal>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/files.h"
#include "learner/checkpoint.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using nlohmann::json;
using std::chrono::seconds;
using system_testing::last_json_line;
using system_testing::launch_argv;
using system_testing::LaunchProcess;
using system_testing::temp_dir;
using system_testing::test_domain;
using system_testing::wait_until;

TEST(SystemLaunchNonFinite, SkippedStepsAreCountedInStatusJsonl) {
  const std::string run = temp_dir("launch_nonfinite");
  std::vector<std::string> args =
      launch_argv(run, test_domain(22), 1, {"--episodes", "10000000", "--eval-episodes", "1"});
  for (const char* s :
       {"train.actor_lr=1e30", "train.batch_size=64", "train.warmup_transitions=200",
        "dds.status_period_ms=100", "dds.checkpoint_period_s=1"}) {
    args.emplace_back("--set");
    args.emplace_back(s);
  }
  LaunchProcess launch(args, run + "/launch.out");
  auto nonfinite = [&](const char* kind) -> int64_t {
    const json s = last_json_line(run + "/status.jsonl");
    return s.is_null() ? -1 : s["nonfinite"][kind].get<int64_t>();
  };
  ASSERT_TRUE(
      wait_until([&] { return nonfinite("gradients") + nonfinite("weights") > 10; }, seconds(60)))
      << last_json_line(run + "/status.jsonl") << "\n"
      << read_file(run + "/launch.out");
  EXPECT_TRUE(wait_until(
      [&] {
        const json s = last_json_line(run + "/status.jsonl");
        return !s.is_null() && s["dropped"]["non_finite"].get<int64_t>() > 0;
      },
      seconds(30)));
  ASSERT_EQ(kill(launch.pid(), SIGTERM), 0);
  launch.wait_exit(seconds(120));  // the final checkpoint is written at the stop

  EXPECT_NE(read_file(run + "/logs/learner.log").find("network agent0/actor:"), std::string::npos);
  // What it saved is finite, so it loads (a checkpoint with NaN would be refused).
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(run, &used);
  for (const auto& net : ckpt.learner().networks()) {
    for (const float x : net.params()) ASSERT_TRUE(std::isfinite(x)) << net.name() << " " << used;
  }
  std::filesystem::remove_all(run);
}

}  // namespace
}  // namespace cimarl
