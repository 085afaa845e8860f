// Statistics of the results file (Student-t, Welch) against known values, and the plan
// parser on the shipped plans.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "cli/experiment/plan.h"
#include "cli/experiment/results.h"
#include "cli/experiment/stats.h"
#include "common/files.h"

namespace cimarl::experiment {
namespace {

TEST(ExperimentStats, MeanAndSampleStd) {
  EXPECT_DOUBLE_EQ(mean({1, 2, 3, 4, 5}), 3.0);
  EXPECT_DOUBLE_EQ(sample_std({1, 2, 3, 4, 5}), std::sqrt(2.5));  // n - 1
  EXPECT_DOUBLE_EQ(sample_std({7}), 0.0);
  EXPECT_DOUBLE_EQ(mean({}), 0.0);
}

TEST(ExperimentStats, IncompleteBetaClosedForms) {
  EXPECT_NEAR(incomplete_beta(1, 1, 0.3), 0.3, 1e-14);
  EXPECT_NEAR(incomplete_beta(2.5, 1, 0.6), std::pow(0.6, 2.5), 1e-13);
  // I_x(2, 3) = sum_{j=2..4} C(4, j) x^j (1 - x)^(4 - j)
  EXPECT_NEAR(incomplete_beta(2, 3, 0.4), 0.5248, 1e-13);
  EXPECT_NEAR(incomplete_beta(2, 3, 0.9), 1 - incomplete_beta(3, 2, 0.1), 1e-13);
  EXPECT_EQ(incomplete_beta(2, 3, 0), 0);
  EXPECT_EQ(incomplete_beta(2, 3, 1), 1);
  EXPECT_TRUE(std::isnan(incomplete_beta(-1, 3, 0.5)));
}

TEST(ExperimentStats, StudentTKnownValues) {
  EXPECT_NEAR(student_t_two_sided_p(2.0, 10), 0.0733880348, 1e-8);
  EXPECT_NEAR(student_t_two_sided_p(-2.0, 10), 0.0733880348, 1e-8);
  EXPECT_NEAR(student_t_two_sided_p(1.0, 1), 0.5, 1e-12);                      // Cauchy
  EXPECT_NEAR(student_t_two_sided_p(3.0, 2), 1 - 3 / std::sqrt(11.0), 1e-12);  // df = 2 closed form
  EXPECT_NEAR(student_t_two_sided_p(0.0, 7), 1.0, 1e-12);
  // Large df: the normal distribution (two-sided 5% at 1.959964).
  EXPECT_NEAR(student_t_two_sided_p(1.959964, 1e7), 0.05, 1e-5);
  EXPECT_NEAR(student_t_cdf(-2.0, 10), 0.0366940174, 1e-8);
  EXPECT_NEAR(student_t_cdf(2.0, 10), 1 - 0.0366940174, 1e-8);
  EXPECT_NEAR(student_t_cdf(0.0, 3.5), 0.5, 1e-12);
  EXPECT_EQ(student_t_two_sided_p(INFINITY, 4), 0);
}

TEST(ExperimentStats, WelchMatchesHandComputedExample) {
  // a: mean 3, var 2.5, n 5 (va/n = 0.5); b: mean 4, var 4, n 3 (vb/n = 4/3).
  // t = -1 / sqrt(11/6); df = (11/6)^2 / (0.5^2 / 4 + (4/3)^2 / 2) = 3.53285 (Satterthwaite).
  const WelchResult w = welch_t_test({1, 2, 3, 4, 5}, {2, 4, 6});
  ASSERT_TRUE(w.valid);
  EXPECT_NEAR(w.t, -1 / std::sqrt(11.0 / 6), 1e-12);
  EXPECT_NEAR(w.df, (121.0 / 36) / (0.0625 + 16.0 / 18), 1e-12);
  EXPECT_NEAR(w.df, 3.532846715, 1e-8);
  EXPECT_NEAR(w.p, 0.506214, 1e-5);  // numerical integral of the t density
  EXPECT_FALSE(welch_t_test({1}, {2, 3}).valid);
  EXPECT_FALSE(welch_t_test({1, 1}, {2, 2}).valid);  // no variance at all
}

TEST(ExperimentStats, PaperPercentages) {
  // Table I: MADDPG coverage 2.28 vs 2.63, distance 0.57 vs 0.17.
  EXPECT_EQ(percent_text(2.28 - 2.63, 2.63), "-13.31%");
  EXPECT_EQ(percent_text(0.17 - 0.57, 0.17), "-235.29%");
  EXPECT_EQ(percent_text(1.0, 0.0), "n/a");
}

TEST(ExperimentPlan, ResultsDefaultToTheirOwnFolderUnderDocsResults) {
  std::string text = read_file(std::string(CIMARL_SOURCE_DIR) + "/configs/plans/smoke.pbtxt");
  const size_t at = text.find("\nresults:");
  ASSERT_NE(at, std::string::npos);
  text.erase(at + 1, text.find('\n', at + 1) - at);
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cimarl_plan_" + std::to_string(::getpid()) + ".pbtxt"))
                               .string();
  write_file_atomic(path, text);
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(CIMARL_SOURCE_DIR);
  const LoadedPlan lp = load_plan(path, {}, false);
  std::filesystem::current_path(cwd);
  std::filesystem::remove(path);
  EXPECT_EQ(lp.results, "docs/results/smoke/RESULTS.md");
}

TEST(ExperimentPlan, ShippedPaperPlanParses) {
  // Plan paths (configs, includes) are relative to the repository root, as the README runs it.
  const auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(CIMARL_SOURCE_DIR);
  const LoadedPlan lp = load_plan("configs/plans/paper.pbtxt", {}, false);
  std::filesystem::current_path(cwd);
  ASSERT_EQ(lp.plan.task_size(), 2);
  EXPECT_EQ(lp.out, "runs/experiment_paper");
  EXPECT_EQ(lp.results, "docs/results/paper/RESULTS.md");
  EXPECT_EQ(lp.jobs, 2);
  int main_entries = 0, ablations = 0;
  for (const auto& e : lp.plan.entry()) {
    (e.group() == Entry::MAIN ? main_entries : ablations)++;
  }
  EXPECT_EQ(main_entries, 4);
  EXPECT_EQ(ablations, 4);
  EXPECT_EQ(lp.runs.size(), 2u * (4 * 5 + 4 * 3));
  EXPECT_EQ(lp.runs.front().dir, "runs/experiment_paper/sparse_spread/CIMADDPG_s1");
  EXPECT_EQ(lp.runs.front().config, "configs/cimaddpg_sparse_spread.pbtxt");
  EXPECT_EQ(lp.plan.task(0).paper_size(), 4);
}

TEST(ExperimentPlan, TrainCommandHasThreadsOneThenOverrides) {
  RunSpec r;
  r.config = "configs/x.pbtxt";
  r.seed = 3;
  r.episodes = 500;
  r.sets = {"train.threads=1", "curiosity.assignment=UNIFORM"};
  r.dir = "runs/p/sparse_spread/A_s3";
  EXPECT_EQ(shell_join(train_args(r)),
            "train configs/x.pbtxt --seed 3 --episodes 500 --set train.threads=1 --set "
            "curiosity.assignment=UNIFORM --out runs/p/sparse_spread/A_s3 --no-progress");
  EXPECT_EQ(shell_join(resume_args(r)),
            "train --resume runs/p/sparse_spread/A_s3 --episodes 500 --no-progress");
  EXPECT_EQ(label_slug("CIMADDPG no GCAM"), "CIMADDPG_no_GCAM");
  EXPECT_EQ(shell_join({"a b", "it's"}), "'a b' 'it'\\''s'");
}

}  // namespace
}  // namespace cimarl::experiment
