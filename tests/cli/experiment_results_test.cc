// The results of `cimarl experiment` from hand-made run folders, no training: learning speed
// on metrics.csv files written here (reached, not reached and censored, the area over the
// span), a TurtleBot3 plan's page (the scenario's metrics planar and dynamic, the speed
// table, the binaries that trained the runs), and two plans in one results folder keeping
// their own figures.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli/experiment/learning_speed.h"
#include "cli/experiment/plan.h"
#include "cli/experiment/results.h"
#include "cli/experiment/run_files.h"
#include "common/files.h"

namespace cimarl::experiment {
namespace {

namespace fs = std::filesystem;

class ExperimentResults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() /
            ("cimarl_results_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string dir_;
};

// metrics.csv of a TurtleBot3 run: a row every 100 episodes (+ `jitter`, as rows land when
// episodes end), eval2 every 500 with success `success(at)` (the last evaluation's on every
// row), eval every 1000.
void write_metrics(const std::string& run_dir, int jitter, double (*success)(int64_t)) {
  make_dirs(run_dir);
  std::ostringstream csv;
  csv << "episode,env_steps,updates,wall_s,return,success_rate,collision_rate,steps_to_goal,"
         "agent0/critic_loss,eval/episode,eval/success_rate,eval/collision_rate,"
         "eval/steps_to_goal,eval/return,eval2/episode,eval2/success_rate,eval2/collision_rate,"
         "eval2/steps_to_goal,eval2/return\n";
  for (int64_t ep = 100; ep <= 6000; ep += 100) {
    const int64_t e1 = ep / 1000 * 1000, e2 = ep / 500 * 500;
    csv << ep + (ep < 6000 ? jitter : 0) << ",1,1,1," << ep / 1000.0 << ",0.5,0.2,100,0.1," << e1
        << ",0.5,0.2,100,1," << e2 << "," << (e2 > 0 ? success(e2) : 0.0) << ",0.1,90,2\n";
  }
  write_file_atomic(run_dir + "/metrics.csv", csv.str());
}

TEST_F(ExperimentResults, LearningSpeedOfAPeriodicEvaluationAndOfTheTrainingReturn) {
  write_metrics(dir_ + "/run", 0, [](int64_t e) { return e >= 1500 ? 0.9 : 0.4; });
  // eval2/success_rate at the episodes of its evaluations: 500, 1000, ..., 6000.
  const std::vector<CurvePoint> c = read_curve(dir_ + "/run", "eval2/success_rate");
  ASSERT_EQ(c.size(), 12u);
  EXPECT_EQ(c.front().episode, 500);
  EXPECT_EQ(c.back().episode, 6000);
  const LearningSpeed s = learning_speed(c, 0.8);
  EXPECT_TRUE(s.has_curve);
  EXPECT_TRUE(s.reached);
  EXPECT_EQ(s.episodes_to_level, 1500);
  // 0.4 over 500-1000, a ramp 1000-1500, 0.9 over 1500-6000: (200 + 325 + 4050) / 5500.
  EXPECT_NEAR(s.normalised_auc, (0.4 * 500 + 0.65 * 500 + 0.9 * 4500) / 5500, 1e-12);

  const LearningSpeed never = learning_speed(c, 0.95);
  EXPECT_FALSE(never.reached);
  EXPECT_EQ(never.episodes_to_level, 6000);  // censored at the last point

  // The training return (a column without P/episode): every logged row, 100 ... 6000.
  const std::vector<CurvePoint> ret = read_curve(dir_ + "/run", "return");
  ASSERT_EQ(ret.size(), 60u);
  const LearningSpeed rs = learning_speed(ret, 2.0);  // return = episode / 1000
  EXPECT_TRUE(rs.reached);
  EXPECT_EQ(rs.episodes_to_level, 2000);
  EXPECT_NEAR(rs.normalised_auc, (0.1 + 6.0) / 2, 1e-9);  // a straight line

  EXPECT_FALSE(learning_speed({}, 0.5).has_curve);
  EXPECT_DOUBLE_EQ(learning_speed({{700, 0.3}}, 0.5).normalised_auc, 0.3);
}

TEST_F(ExperimentResults, CurvesOfSeveralSeedsMeetOnTheLoggingGrid) {
  // Rows at the first episode count >= 100, 200, ... (episodes ending at different steps),
  // and the row a stopped run writes on its way out (250).
  const std::vector<CurvePoint> rows = {{101, 1}, {203, 2}, {250, 7}, {300, 3}, {402, 4}};
  const std::vector<CurvePoint> grid = on_logging_grid(rows, 100);
  ASSERT_EQ(grid.size(), 4u);
  const int64_t at[] = {100, 200, 300, 400};
  const double value[] = {1, 2, 3, 4};
  for (size_t i = 0; i < grid.size(); ++i) {
    EXPECT_EQ(grid[i].episode, at[i]);
    EXPECT_EQ(grid[i].value, value[i]);
  }
  EXPECT_EQ(on_logging_grid(rows, 0).size(), rows.size());
  // The period is the run's: log_every_episodes, or the schedule of a periodic evaluation.
  make_dirs(dir_ + "/run");
  write_file_atomic(dir_ + "/run/config.pbtxt",
                    "train { log_every_episodes: 50 eval_every_episodes: 1000 "
                    "eval2_every_episodes: 500 }\n");
  EXPECT_EQ(logging_period(dir_ + "/run", "return"), 50);
  EXPECT_EQ(logging_period(dir_ + "/run", "eval/success_rate"), 1000);
  EXPECT_EQ(logging_period(dir_ + "/run", "eval2/success_rate"), 500);
  EXPECT_EQ(logging_period(dir_ + "/none", "return"), 0);
}

TEST_F(ExperimentResults, EvalJsonOfTurtleBot3GivesItsMetricsInOrder) {
  const EvalResult r = parse_eval_json(
      R"({"scenario": "turtlebot3_nav", "algorithm": "ddpg", "episodes": 100,)"
      R"( "success_rate_mean": 0.9, "success_rate_std": 0.1, "collision_rate_mean": 0.05,)"
      R"( "collision_rate_std": 0.02, "steps_to_goal_mean": 120, "steps_to_goal_std": 30,)"
      R"( "success_rate": 0.9, "collision_rate": 0.05, "return_mean": 25.5})",
      "test");
  ASSERT_EQ(r.metrics.size(), 3u);
  EXPECT_EQ(r.metrics[0].name, "success_rate");
  EXPECT_EQ(r.metrics[1].name, "collision_rate");
  EXPECT_EQ(r.metrics[2].name, "steps_to_goal");
  EXPECT_DOUBLE_EQ(r.metric("steps_to_goal")->std, 30);
  EXPECT_DOUBLE_EQ(r.return_mean, 25.5);
  EXPECT_THROW(parse_eval_json(R"({"episodes": 3})", "test"), std::runtime_error);
}

// A finished run folder: metrics.csv, the evaluations planar and dynamic, trained_by.jsonl.
void fake_run(const std::string& run_dir, double success, double collision, double dynamic,
              int reach_at, const std::string& describe) {
  static int reach;
  reach = reach_at;
  write_metrics(run_dir, 1, [](int64_t e) { return reach > 0 && e >= reach ? 0.85 : 0.3; });
  auto eval_json = [](double s, double c) {
    std::ostringstream j;
    j << R"({"scenario": "turtlebot3_nav", "algorithm": "x", "episodes": 100, "success_rate_mean": )"
      << s << R"(, "success_rate_std": 0.1, "collision_rate_mean": )" << c
      << R"(, "collision_rate_std": 0.1, "steps_to_goal_mean": 150, "steps_to_goal_std": 20,)"
      << R"( "success_rate": )" << s << R"(, "collision_rate": )" << c << R"(, "return_mean": 20})"
      << "\n";
    return j.str();
  };
  write_file_atomic(run_dir + ".eval.json", eval_json(success, collision));
  write_file_atomic(run_dir + ".eval.dynamic.json", eval_json(dynamic, collision));
  write_file_atomic(run_dir + "/trained_by.jsonl",
                    R"({"commit": "0123456789abcdef0123456789abcdef01234567", "describe": ")" +
                        describe + R"(", "command": "train", "utc": "2024-01-01T00:00:00Z"})" +
                        "\n");
}

std::string tb3_plan(const std::string& dir, const std::string& name, const std::string& results) {
  const std::string configs = std::string(CIMARL_SOURCE_DIR) + "/configs/";
  return "name: \"" + name + "\"\nout: \"" + dir + "/runs\"\nresults: \"" + results +
         "\"\neval_episodes: 100\n"
         "task { scenario: \"turtlebot3_nav\" episodes: 6000 eval_label: \"planar\"\n"
         "  extra_eval { label: \"dynamic\" set: \"env.fidelity=dynamic\" }\n"
         "  speed_metric: \"eval2/success_rate\" speed_level: 0.8\n"
         "  curve: \"return\" curve: \"eval2/success_rate\" curve: \"eval2/collision_rate\" }\n"
         "entry { label: \"CIMADDPG\" config: \"" +
         configs + "cimaddpg_{scenario}.pbtxt\" seeds: [1, 2, 3] reference: true }\n" +
         "entry { label: \"MADDPG\" config: \"" + configs +
         "maddpg_{scenario}.pbtxt\" seeds: [1, 2, 3] }\n";
}

// The row of `label` in the first table after `heading`, split into cells.
std::vector<std::string> table_row(const std::string& md, const std::string& heading,
                                   const std::string& label) {
  const size_t at = md.find(heading);
  if (at == std::string::npos) return {};
  const size_t row = md.find("\n| " + label + " ", at);
  if (row == std::string::npos) return {};
  const std::string line = md.substr(row + 1, md.find('\n', row + 1) - row - 1);
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  std::getline(ss, cell, '|');
  while (std::getline(ss, cell, '|')) {
    cell.erase(0, cell.find_first_not_of(' '));
    cell.erase(cell.find_last_not_of(' ') + 1);
    cells.push_back(cell);
  }
  return cells;
}

TEST_F(ExperimentResults, TurtleBot3PageHasItsMetricsPlanarAndDynamicAndLearningSpeed) {
  const std::string runs = dir_ + "/runs/turtlebot3_nav/";
  const double cim_success[] = {0.85, 0.9, 0.95};
  const int cim_reach[] = {1000, 1500, 2000};
  const double mad_success[] = {0.6, 0.7, 0.8};
  const int mad_reach[] = {3000, 3500, 0};  // seed 3 never reaches 0.8
  for (int s = 0; s < 3; ++s) {
    const std::string seed = std::to_string(s + 1);
    fake_run(runs + "CIMADDPG_s" + seed, cim_success[s], 0.1, cim_success[s] - 0.05, cim_reach[s],
             "v-test-1");
    fake_run(runs + "MADDPG_s" + seed, mad_success[s], 0.2, mad_success[s] - 0.1, mad_reach[s],
             "v-test-2");
  }
  write_file_atomic(dir_ + "/tb3.pbtxt", tb3_plan(dir_, "tb3", dir_ + "/docs/TB3.md"));
  const LoadedPlan lp = load_plan(dir_ + "/tb3.pbtxt", {});
  const ResultsReport report = write_results(lp);
  EXPECT_EQ(report.runs_done, 6);
  const std::string md = read_file(dir_ + "/docs/TB3.md");

  // The scenario's metrics, planar then dynamic; no particle column.
  const size_t head = md.find("| entry | seeds |");
  ASSERT_NE(head, std::string::npos) << md;
  const std::string header = md.substr(head, md.find('\n', head) - head);
  EXPECT_EQ(header,
            "| entry | seeds | success_rate (planar) | vs CIMADDPG | collision_rate (planar) | vs "
            "CIMADDPG | steps_to_goal (planar) | vs CIMADDPG | success_rate (dynamic) | vs "
            "CIMADDPG | collision_rate (dynamic) | vs CIMADDPG | steps_to_goal (dynamic) | vs "
            "CIMADDPG |");
  const auto mad = table_row(md, "## turtlebot3_nav", "MADDPG");
  ASSERT_EQ(mad.size(), 14u) << md;
  EXPECT_EQ(mad[1], "3");
  EXPECT_EQ(mad[2], "0.700 ± 0.100");
  EXPECT_EQ(mad[3], "-22.22%");  // (0.7 - 0.9) / 0.9
  EXPECT_EQ(mad[4], "0.200 ± 0.000");
  EXPECT_EQ(mad[5], "-100.00%");       // fewer collisions are better: (0.1 - 0.2) / 0.1
  EXPECT_EQ(mad[8], "0.600 ± 0.100");  // dynamic
  EXPECT_EQ(md.find("coverage"), std::string::npos);
  EXPECT_NE(md.find("against each entry on the per-seed means of the planar evaluation"),
            std::string::npos);
  EXPECT_NE(md.find("against each entry on the per-seed means of the dynamic evaluation"),
            std::string::npos);
  EXPECT_EQ(table_row(md, "of the dynamic evaluation", "MADDPG").size(), 10u);

  // Learning speed: CIMADDPG reaches 0.8 at 1000, 1500, 2000; MADDPG at 3000, 3500 and
  // never (its last evaluation, 6000, counted as a censored value).
  const auto cim_speed = table_row(md, "learning speed", "CIMADDPG (reference)");
  ASSERT_EQ(cim_speed.size(), 5u) << md;
  EXPECT_EQ(cim_speed[2], "3 of 3");
  EXPECT_EQ(cim_speed[3], "1500 ± 500");
  const auto mad_speed = table_row(md, "learning speed", "MADDPG");
  ASSERT_EQ(mad_speed.size(), 5u);
  EXPECT_EQ(mad_speed[2], "2 of 3");
  EXPECT_EQ(mad_speed[3], "4167 ± 1607");
  const auto welch = table_row(md, "vs | episodes t", "MADDPG");
  ASSERT_EQ(welch.size(), 7u) << md;
  EXPECT_LT(std::stod(welch[1]), 0);  // CIMADDPG sooner
  const auto per_seed = table_row(md, "Per seed: episodes to 0.8", "MADDPG");
  ASSERT_EQ(per_seed.size(), 4u) << md;
  EXPECT_EQ(per_seed[1].rfind("3000 / ", 0), 0u) << per_seed[1];
  EXPECT_EQ(per_seed[3].rfind(">= 6000 / ", 0), 0u) << per_seed[3];

  // Provenance: the binaries that trained the runs, from their trained_by.jsonl.
  EXPECT_NE(md.find("`v-test-1` (commit `0123456789ab`) for 3 of 6 finished runs"),
            std::string::npos)
      << md.substr(0, 800);
  EXPECT_NE(md.find("`v-test-2` (commit `0123456789ab`) for 3 of 6 finished runs"),
            std::string::npos);
  // Per-seed results name the planar and the dynamic numbers.
  EXPECT_NE(md.find("0.700 / 0.200 / 150.000; dynamic 0.600 / 0.200 / 150.000"), std::string::npos)
      << md;
  for (const char* curve : {"return", "eval2_success_rate", "eval2_collision_rate"}) {
    const std::string stem = "tb3_turtlebot3_nav_" + std::string(curve);
    EXPECT_NE(md.find("(figures/" + stem + ".png)"), std::string::npos) << stem << "\n" << md;
    EXPECT_TRUE(fs::exists(dir_ + "/docs/figures/" + stem + ".dat")) << stem;
  }
}

TEST_F(ExperimentResults, TwoPlansInOneResultsFolderKeepTheirOwnFigures) {
  const std::string runs = dir_ + "/runs/turtlebot3_nav/";
  for (const char* entry : {"CIMADDPG", "MADDPG"}) {
    for (int s = 1; s <= 3; ++s) {
      fake_run(runs + entry + "_s" + std::to_string(s), 0.5, 0.1, 0.4, 1000 * s, "v");
    }
  }
  write_file_atomic(dir_ + "/a.pbtxt", tb3_plan(dir_, "plan_a", dir_ + "/docs/A.md"));
  write_file_atomic(dir_ + "/b.pbtxt", tb3_plan(dir_, "plan_b", dir_ + "/docs/B.md"));
  write_results(load_plan(dir_ + "/a.pbtxt", {}));
  const std::string a_dat = dir_ + "/docs/figures/plan_a_turtlebot3_nav_eval2_success_rate.dat";
  ASSERT_TRUE(fs::exists(a_dat));
  const std::string a_before = read_file(a_dat);
  write_results(load_plan(dir_ + "/b.pbtxt", {}));
  EXPECT_EQ(read_file(a_dat), a_before);
  EXPECT_TRUE(fs::exists(dir_ + "/docs/figures/plan_b_turtlebot3_nav_eval2_success_rate.dat"));
  EXPECT_NE(read_file(dir_ + "/docs/A.md").find("figures/plan_a_turtlebot3_nav_return.png"),
            std::string::npos);
  EXPECT_NE(read_file(dir_ + "/docs/B.md").find("figures/plan_b_turtlebot3_nav_return.png"),
            std::string::npos);
  EXPECT_NE(figure_stem("plan_a", "sparse_spread", "return"),
            figure_stem("plan_b", "sparse_spread", "return"));
}

// A plan's `link` pages are listed under "Notes" by their first heading, linked relative to
// the results page, and not pasted into it (the page of `include` is).
TEST_F(ExperimentResults, LinkedNotesAreListedByTheirHeadingRelativeToThePage) {
  const std::string runs = dir_ + "/runs/turtlebot3_nav/";
  for (const char* entry : {"CIMADDPG", "MADDPG"}) {
    for (int s = 1; s <= 3; ++s) {
      fake_run(runs + entry + "_s" + std::to_string(s), 0.5, 0.1, 0.4, 1000 * s, "v");
    }
  }
  make_dirs(dir_ + "/docs/results/tb3");
  write_file_atomic(dir_ + "/docs/results/tb3/why.md",
                    "\n## How the settings were chosen\n\nBODY OF THE NOTE\n");
  write_file_atomic(dir_ + "/docs/spec.md", "no heading here\n");
  write_file_atomic(dir_ + "/tb3.pbtxt",
                    tb3_plan(dir_, "tb3", dir_ + "/docs/results/tb3/RESULTS.md") + "link: \"" +
                        dir_ + "/docs/results/tb3/why.md\"\nlink: \"" + dir_ + "/docs/spec.md\"\n");
  write_results(load_plan(dir_ + "/tb3.pbtxt", {}));
  const std::string md = read_file(dir_ + "/docs/results/tb3/RESULTS.md");
  EXPECT_NE(md.find("## Notes\n\n- [How the settings were chosen](why.md)\n"), std::string::npos)
      << md;
  EXPECT_NE(md.find("- [" + dir_ + "/docs/spec.md](../../spec.md)\n"), std::string::npos) << md;
  EXPECT_EQ(md.find("BODY OF THE NOTE"), std::string::npos) << md;
}

}  // namespace
}  // namespace cimarl::experiment
