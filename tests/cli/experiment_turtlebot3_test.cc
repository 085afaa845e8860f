// The shipped TurtleBot3 smoke plan run end to end as a user would: training with both
// periodic evaluations, the evaluation planar and on the dynamic robot, and a results page
// with the scenario's columns, the learning speed and figures named by plan and scenario.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/files.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;
using testing::run_cimarl;

TEST(ExperimentTurtleBot3, SmokePlanTrainsEvaluatesPlanarAndDynamicAndWritesTheSpeedTable) {
  const std::string dir =
      (fs::temp_directory_path() / ("cimarl_experiment_tb3_" + std::to_string(::getpid())))
          .string();
  fs::remove_all(dir);
  // The shipped plans' paths are relative to the repository root: run from there.
  const fs::path here = fs::current_path();
  fs::current_path(CIMARL_SOURCE_DIR);
  const auto r = run_cimarl("experiment configs/plans/turtlebot3_smoke.pbtxt --out " + dir +
                            "/runs --results " + dir + "/docs/R.md");
  fs::current_path(here);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 of 2 runs done"), std::string::npos) << r.output;

  const std::string run = dir + "/runs/turtlebot3_nav/MADDPG_s1";
  std::ifstream csv(run + "/metrics.csv");
  std::string header;
  std::getline(csv, header);
  for (const char* column : {"eval/success_rate", "eval2/episode", "eval2/success_rate",
                             "eval2/collision_rate", "eval2/return"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column << " not in " << header;
  }
  for (const char* file : {".eval.json", ".eval.dynamic.json"}) {
    const auto j = nlohmann::json::parse(read_file(run + file));
    EXPECT_EQ(j["episodes"], 4) << file;
    EXPECT_TRUE(j.contains("success_rate_mean")) << file;
  }
  // The binary that trained the run: this build's commit (or "unknown" outside git).
  const auto built = nlohmann::json::parse(read_file(run + "/trained_by.jsonl"));
  EXPECT_EQ(built["command"], "train");
  EXPECT_TRUE(
      std::regex_match(built["commit"].get<std::string>(), std::regex("[0-9a-f]{40}|unknown")))
      << built.dump();

  const std::string md = read_file(dir + "/docs/R.md");
  for (const char* text :
       {"| success_rate (planar) | vs MADDPG | collision_rate (planar) |",
        "| success_rate (dynamic) | vs MADDPG | collision_rate (dynamic) |",
        "### turtlebot3_nav: learning speed", "| DDPG | 1 | ", "runs trained by `",
        "(figures/turtlebot3_smoke_turtlebot3_nav_eval2_success_rate.png)",
        "(figures/turtlebot3_smoke_turtlebot3_nav_eval2_collision_rate.png)",
        "(figures/turtlebot3_smoke_turtlebot3_nav_return.png)"}) {
    EXPECT_NE(md.find(text), std::string::npos) << text << "\n" << md;
  }
  // Per seed: episodes to 0.8 (or ">= 8", not reached in 8 episodes) / area.
  EXPECT_TRUE(std::regex_search(md, std::regex(R"(\| MADDPG \| (>= )?[0-9]+ / [0-9.]+ \|)"))) << md;
  const std::string png =
      dir + "/docs/figures/turtlebot3_smoke_turtlebot3_nav_eval2_success_rate.png";
  EXPECT_TRUE(fs::exists(png));
  EXPECT_TRUE(fs::exists(dir + "/docs/figures/turtlebot3_smoke_turtlebot3_nav_return.svg"));
  if (!HasFailure()) fs::remove_all(dir);
}

TEST(ExperimentTurtleBot3, ShippedPlanIsTheComparisonOfIssue18) {
  const fs::path here = fs::current_path();
  fs::current_path(CIMARL_SOURCE_DIR);
  const auto r =
      run_cimarl("experiment configs/plans/turtlebot3.pbtxt --dry-run --out /nonexistent");
  fs::current_path(here);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("15 runs, 15 to do, 2 at a time"), std::string::npos) << r.output;
  const std::string dynamic_eval =
      std::string("--episodes 100 --seed 12345 --json --set env.fidelity=dynamic | tail -n 1 > ") +
      "/nonexistent/turtlebot3_nav/MADDPG_s3.eval.dynamic.json";
  for (const std::string& text :
       {std::string("turtlebot3_nav/CIMADDPG_s5 [new]"),
        std::string("turtlebot3_nav/DDPG_s1 [new]"),
        std::string("configs/ddpg_turtlebot3_nav.pbtxt --seed 1 --episodes 6000"),
        std::string("--set train.eval2_every_episodes=500 --set train.eval2_episodes=100"),
        dynamic_eval}) {
    EXPECT_NE(r.output.find(text), std::string::npos) << text << "\n" << r.output;
  }
}

TEST(ExperimentTurtleBot3, ExtraEvaluationsAndSpeedFieldsAreChecked) {
  const std::string dir =
      (fs::temp_directory_path() / ("cimarl_experiment_tb3_bad_" + std::to_string(::getpid())))
          .string();
  make_dirs(dir);
  const std::string head = "name: \"bad\"\nout: \"" + dir + "/runs\"\n";
  const std::string entry = "entry { label: \"A\" config: \"" + std::string(CIMARL_SOURCE_DIR) +
                            "/configs/maddpg_{scenario}.pbtxt\" seeds: 1 reference: true }\n";
  struct Case {
    std::string task, expect;
  };
  const Case cases[] = {
      {"extra_eval { label: \"dyn\" set: \"train.gamma=0.9\" }",
       "field extra_eval.set = \"train.gamma=0.9\": must be env.<field>=<value>"},
      {"extra_eval { label: \"dyn\" set: \"env.fidelty=dynamic\" }", "no field 'fidelty'"},
      {"eval_label: \"x\" extra_eval { label: \"x\" set: \"env.fidelity=dynamic\" }",
       "field extra_eval.label = \"x\": names two evaluations"},
      {"speed_metric: \"eval2/success_rate\"", "field speed_level: is required with speed_metric"},
  };
  for (const auto& c : cases) {
    const std::string plan = dir + "/bad.pbtxt";
    write_file_atomic(
        plan, head + "task { scenario: \"turtlebot3_nav\" episodes: 10 " + c.task + " }\n" + entry);
    const auto r = run_cimarl("experiment " + plan + " --dry-run");
    EXPECT_EQ(r.exit_code, 2) << c.task << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.expect << "\n" << r.output;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
