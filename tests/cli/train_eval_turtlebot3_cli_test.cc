// `cimarl train` and `cimarl eval` on the TurtleBot3 configs as a user runs them: a short
// CIMADDPG run with the periodic evaluation, `eval --json` with the contract keys, the same
// checkpoint evaluated on the dynamic robot with `--set env.fidelity=dynamic`, and `--set`s
// that would change what the checkpoint is refused naming the field.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::last_line;
using testing::run_cimarl;

const std::string kQuickNav =
    " --set train.batch_size=64 --set train.warmup_transitions=128 --set "
    "train.steps_per_update=25 --set network.hidden=32 --set train.log_every_episodes=4 --set "
    "train.eval_every_episodes=4 --set train.eval_during_episodes=2 --no-progress";

std::string config_path(const std::string& name) {
  return std::string(CIMARL_SOURCE_DIR) + "/configs/" + name;
}

class TurtleBot3Cli : public ::testing::Test {
 protected:
  // One short training run shared by the tests of this suite.
  static void SetUpTestSuite() {
    dir_ =
        (std::filesystem::temp_directory_path() / ("cimarl_cli_tb3_" + std::to_string(::getpid())))
            .string();
    std::filesystem::remove_all(dir_);
    train_ = run_cimarl("train " + config_path("cimaddpg_turtlebot3_nav.pbtxt") +
                        " --episodes 8 --seed 3 --out " + dir_ + "/run" + kQuickNav);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static std::string run_dir() { return dir_ + "/run"; }
  static std::string dir_;
  static testing::RunResult train_;
};

std::string TurtleBot3Cli::dir_;
testing::RunResult TurtleBot3Cli::train_;

TEST_F(TurtleBot3Cli, TrainWritesThePeriodicEvaluationAndEvalJsonHasTheContractKeys) {
  ASSERT_EQ(train_.exit_code, 0) << train_.output;
  std::ifstream csv(run_dir() + "/metrics.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column : {"success_rate", "eval/episode", "eval/success_rate",
                             "eval/collision_rate", "eval/steps_to_goal", "eval/return"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column << " not in " << header;
  }
  const auto r = run_cimarl("eval " + run_dir() + " --episodes 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  for (const char* key :
       {"scenario", "algorithm", "episodes", "success_rate", "collision_rate", "steps_to_goal_mean",
        "success_rate_mean", "success_rate_std", "collision_rate_mean", "collision_rate_std",
        "steps_to_goal_std", "return_mean"}) {
    EXPECT_TRUE(j.contains(key)) << key << " not in " << j.dump();
  }
  EXPECT_EQ(j["scenario"], "turtlebot3_nav");
  EXPECT_EQ(j["algorithm"], "cimaddpg");
  EXPECT_EQ(j["episodes"], 4);
  EXPECT_EQ(j["success_rate"], j["success_rate_mean"]);
  EXPECT_EQ(j["collision_rate"], j["collision_rate_mean"]);
  EXPECT_GE(j["success_rate"].get<double>(), 0.0);
  EXPECT_LE(j["success_rate"].get<double>() + j["collision_rate"].get<double>(), 1.0 + 1e-9);
  EXPECT_GE(j["steps_to_goal_mean"].get<double>(), 1.0);
  EXPECT_LE(j["steps_to_goal_mean"].get<double>(), 500.0);
  EXPECT_FALSE(j.contains("coverage_mean"));
}

TEST_F(TurtleBot3Cli, EvalOnTheDynamicRobotWithSet) {
  ASSERT_EQ(train_.exit_code, 0) << train_.output;
  const auto r =
      run_cimarl("eval " + run_dir() + " --episodes 2 --set env.fidelity=dynamic --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("evaluated with --set env.fidelity=dynamic"), std::string::npos)
      << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_TRUE(j.contains("success_rate")) << j.dump();
  EXPECT_EQ(j["episodes"], 2);
}

TEST_F(TurtleBot3Cli, EvalSetsThatChangeTheCheckpointAreRefusedNamingTheField) {
  ASSERT_EQ(train_.exit_code, 0) << train_.output;
  struct Case {
    std::string set, expect;
  };
  const Case cases[] = {
      {"network.hidden=64", "field network.hidden cannot be changed at evaluation"},
      {"algorithm=maddpg", "field algorithm cannot be changed at evaluation"},
      {"scenario=sparse_spread", "field scenario cannot be changed at evaluation"},
      {"env.fidelity=wheeled", "field env.fidelity = 'wheeled'"},
      {"env.fidelty=dynamic", "no field 'fidelty'"},
  };
  for (const auto& c : cases) {
    const auto r = run_cimarl("eval " + run_dir() + " --episodes 2 --set " + c.set);
    EXPECT_EQ(r.exit_code, 2) << c.set << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.set << ": " << r.output;
  }
}

// The MADDPG config trains as it is (with the quick settings above).
TEST(TurtleBot3CliConfigs, MaddpgConfigTrains) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("cimarl_cli_tb3_maddpg_" + std::to_string(::getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  const auto r = run_cimarl("train " + config_path("maddpg_turtlebot3_nav.pbtxt") +
                            " --episodes 4 --out " + dir + kQuickNav);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" episodes, "), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

// The heading controller is evaluated on a run's own test episodes (no policy loaded).
TEST_F(TurtleBot3Cli, EvalOfTheHeadingControllerOnTheRunsEpisodes) {
  ASSERT_EQ(train_.exit_code, 0) << train_.output;
  const auto r = run_cimarl("eval " + run_dir() + " --controller heading --episodes 24 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("controller heading on turtlebot3_nav"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  EXPECT_EQ(j["algorithm"], "controller:heading");
  EXPECT_GT(j["success_rate"].get<double>(), 0.5);  // it steers at its goal
  const auto bad = run_cimarl("eval " + run_dir() + " --controller wander --episodes 2");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("controller 'wander': scenario 'turtlebot3_nav' has only: heading"),
            std::string::npos)
      << bad.output;
}

double success_of(const testing::RunResult& r) {
  return nlohmann::json::parse(last_line(r.output))["success_rate"].get<double>();
}

// The task's settings learn (configs/ddpg_turtlebot3_nav.pbtxt as it is, 600 episodes, about
// 170,000 env steps, 20-30 s of one core; at 450 episodes: 0.247 against 0.033): the greedy policy
// reaches clearly more goals than the run's untrained policy on the same 50 test episodes. A
// behavioural check; it can fail.
TEST(TurtleBot3Learning, TheGreedyPolicyBeatsTheUntrainedOneOnTheSameEpisodes) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("cimarl_cli_tb3_learns_" + std::to_string(::getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  const auto train = run_cimarl("train " + config_path("ddpg_turtlebot3_nav.pbtxt") +
                                " --episodes 600 --seed 7 --out " + dir +
                                " --set train.eval_every_episodes=0 --no-progress");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const auto trained = run_cimarl("eval " + dir + " --episodes 50 --json");
  const auto untrained = run_cimarl("eval " + dir + " --untrained --episodes 50 --json");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  ASSERT_EQ(untrained.exit_code, 0) << untrained.output;
  std::printf("greedy success after 600 episodes: %.3f, untrained: %.3f\n", success_of(trained),
              success_of(untrained));
  EXPECT_GT(success_of(trained), success_of(untrained) + 0.2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
