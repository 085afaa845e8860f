// `cimarl train` with a learning rate that blows the actors up (train.actor_lr=1e30): the
// skipped steps show in metrics.csv and the log, the checkpoint holds finite weights; a
// checkpoint holding NaN weights is refused by `eval` and by `train --resume`, naming the
// network.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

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

// The last value of a metrics.csv column.
double last_value(const std::string& csv_path, const std::string& column) {
  std::ifstream in(csv_path);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  std::vector<std::string> names, values;
  std::stringstream h(header), v(last);
  for (std::string cell; std::getline(h, cell, ',');) names.push_back(cell);
  for (std::string cell; std::getline(v, cell, ',');) values.push_back(cell);
  for (size_t k = 0; k < names.size() && k < values.size(); ++k) {
    if (names[k] == column) return std::stod(values[k]);
  }
  ADD_FAILURE() << "no column " << column << " in " << header;
  return -1;
}

TEST_F(NonFiniteCli, AHugeActorRateIsCountedAndLeavesFiniteWeights) {
  const std::string run = dir_ + "/run";
  const auto r = run_cimarl("train " + config() + " --episodes 20 --seed 1 --out " + run +
                            " --set train.actor_lr=1e30" + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("network agent0/actor:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("step skipped, last good weights kept"), std::string::npos) << r.output;
  EXPECT_GT(last_value(run + "/metrics.csv", "nonfinite/gradients") +
                last_value(run + "/metrics.csv", "nonfinite/weights"),
            0);
  EXPECT_GT(last_value(run + "/metrics.csv", "agent0/actor/nonfinite_steps"), 0);
  // What it saved loads (no NaN), and evaluates.
  const auto e = run_cimarl("eval " + run + " --episodes 5");
  EXPECT_EQ(e.exit_code, 0) << e.output;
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
