// `cimarl train` with a learning rate that blows the actors up (train.actor_lr=1e30): the run
// stops at the first non-finite action, naming the agent and the weights' version, instead of
// stepping worlds of NaN for the rest of its episodes; a checkpoint holding NaN weights is
// refused by `eval` and by `train --resume`, naming the network. (That the learner counts and
// skips its non-finite steps is tests/learner/nonfinite_test.cc's.)
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/files.h"
#include "learner/checkpoint.h"
#include "tests/support/cli_dir_test.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::run_cimarl;
using NonFiniteCli = testing::CliDirTest;

const std::string kQuick =
    " --set train.batch_size=64 --set train.warmup_transitions=200 --set "
    "train.checkpoint_every_episodes=10 --set train.log_every_episodes=10 --no-progress";

std::string config() {
  return std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
}

TEST_F(NonFiniteCli, AHugeActorRateStopsTheRunAtTheFirstNonFiniteActionNamingIt) {
  const std::string run = dir_ + "/run";
  const auto r = run_cimarl("train " + config() + " --episodes 20 --seed 1 --out " + run +
                            " --set train.actor_lr=1e30" + kQuick);
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("the actor of agent "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gave a non-finite action"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("with policy version "), std::string::npos) << r.output;
  // The untrained actors (version 0) act finely: it is an update that blew them up.
  EXPECT_EQ(r.output.find("with policy version 0:"), std::string::npos) << r.output;
  // The same run at the config's rate goes to its end: the stop is the rate's doing.
  const auto sane =
      run_cimarl("train " + config() + " --episodes 20 --seed 1 --out " + run + "_sane" + kQuick);
  EXPECT_EQ(sane.exit_code, 0) << sane.output;
  EXPECT_EQ(sane.output.find("non-finite"), std::string::npos) << sane.output;
}

TEST_F(NonFiniteCli, ACheckpointWithNaNWeightsIsRefusedByEvalAndResume) {
  const std::string run = dir_ + "/run";
  auto r = run_cimarl("train " + config() + " --episodes 20 --seed 1 --out " + run + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string path;
  proto::Checkpoint ckpt = read_latest_checkpoint(run, &path);
  for (auto& net : *ckpt.mutable_learner()->mutable_networks()) {
    if (net.name() == "agent2/actor") net.set_params(0, std::nanf(""));
  }
  write_checkpoint(path, ckpt);  // a valid envelope: only the values are bad
  const std::string expected = "network 'agent2/actor' holds a non-finite value (nan) at index 0";
  r = run_cimarl("eval " + run + " --episodes 5");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  r = run_cimarl("train --resume " + run + " --episodes 30 --no-progress");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
}

}  // namespace
}  // namespace cimarl
