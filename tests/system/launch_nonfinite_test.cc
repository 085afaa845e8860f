// `cimarl launch` with train.actor_lr=1e30: the learner's first updates blow the actors up
// (huge but finite weights), so the worker's next action is NaN. The worker stops there,
// naming the agent and the weights' version; launch restarts it, the new worker gets the same
// weights and stops too, and launch gives up (exit 3) quoting that line: the run ends loudly
// instead of stalling with replay dropping NaN transitions. The learner's checkpoint, written
// at the ordered stop, holds finite weights (its skipped steps: tests/learner/nonfinite_test.cc).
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

TEST(SystemLaunchNonFinite, BlownUpActorsStopTheRunNamingTheAgent) {
  const std::string run = temp_dir("launch_nonfinite");
  std::vector<std::string> args = launch_argv(
      run, test_domain(22), 1,
      {"--episodes", "10000000", "--eval-episodes", "1", "--max-restarts", "1", "--restart-window",
       "600", "--restart-delay", "0.1", "--restart-delay-max", "0.2"});
  for (const char* s :
       {"train.actor_lr=1e30", "train.batch_size=64", "train.warmup_transitions=200",
        "dds.status_period_ms=100", "dds.checkpoint_period_s=1"}) {
    args.emplace_back("--set");
    args.emplace_back(s);
  }
  LaunchProcess launch(args, run + "/launch.out");
  const int code = launch.wait_exit(seconds(120));
  const std::string out = read_file(run + "/launch.out");
  ASSERT_EQ(code, 3) << out;
  EXPECT_NE(out.find("worker0 failed 2 times"), std::string::npos) << out;
  EXPECT_NE(out.find("the actor of agent "), std::string::npos) << out;  // its last log line
  EXPECT_NE(out.find("gave a non-finite action"), std::string::npos) << out;
  EXPECT_EQ(out.find("with policy version 0:"), std::string::npos) << out;
  // Nothing NaN reached replay: the worker stopped before stepping its envs.
  const json last = last_json_line(run + "/status.jsonl");
  ASSERT_FALSE(last.is_null()) << out;
  EXPECT_EQ(last["dropped"]["non_finite"].get<int64_t>(), 0) << last;
  // What the learner saved is finite, so it loads (a checkpoint with NaN would be refused).
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(run, &used);
  for (const auto& net : ckpt.learner().networks()) {
    for (const float x : net.params()) ASSERT_TRUE(std::isfinite(x)) << net.name() << " " << used;
  }
  std::filesystem::remove_all(run);
}

}  // namespace
}  // namespace cimarl
