// `cimarl experiment PLAN` run as a user would: a tiny plan end to end (results table,
// figures), a second invocation that redoes nothing, and bad plans refused naming the
// file, the field and the value.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <thread>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/files.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::run_cimarl;
namespace fs = std::filesystem;

class ExperimentCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() /
            ("cimarl_experiment_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string write(const std::string& name, const std::string& text) {
    std::string path = dir_ + "/" + name;
    write_file_atomic(path, text);
    return path;
  }
  // DDPG and MADDPG (the reference) on sparse_spread, 2 seeds, a few hundred episodes.
  std::string tiny_plan(const std::string& extra_entry = "") {
    const std::string configs = std::string(CIMARL_SOURCE_DIR) + "/configs/";
    return "name: \"tiny\"\nout: \"" + dir_ + "/runs\"\nresults: \"" + dir_ +
           "/docs/RESULTS.md\"\njobs: 2\neval_episodes: 20\n"
           "set: \"train.batch_size=64\"\nset: \"train.warmup_transitions=200\"\n"
           "set: \"train.log_every_episodes=1\"\nset: \"train.checkpoint_every_episodes=100\"\n"
           "task { scenario: \"sparse_spread\" title: \"Table I\" episodes: 600\n"
           "  paper { label: \"MADDPG\" coverage: 2.28 distance: 0.57 }\n"
           "  paper { label: \"DDPG\" coverage: 1.91 distance: 0.86 } }\n"
           "entry { label: \"MADDPG\" config: \"" +
           configs + "maddpg_{scenario}.pbtxt\" seeds: [1, 2] reference: true }\n" +
           "entry { label: \"DDPG\" config: \"" + configs +
           "ddpg_{scenario}.pbtxt\" seeds: [1, 2] }\n" + extra_entry;
  }
  // A one-run DDPG plan of `episodes` on sparse_spread, long enough to interrupt.
  std::string long_plan(int episodes) {
    const std::string configs = std::string(CIMARL_SOURCE_DIR) + "/configs/";
    return "name: \"long\"\nout: \"" + dir_ + "/runs\"\nresults: \"" + dir_ +
           "/R.md\"\neval_episodes: 10\nset: \"train.batch_size=64\"\n"
           "set: \"train.warmup_transitions=200\"\nset: \"train.log_every_episodes=20\"\n"
           "task { scenario: \"sparse_spread\" episodes: " +
           std::to_string(episodes) + " }\nentry { label: \"DDPG\" config: \"" + configs +
           "ddpg_{scenario}.pbtxt\" seeds: 1 reference: true }\n";
  }
  // `cimarl experiment PLAN [--grace G]` as a child writing stdout and stderr to `out`; its pid.
  static pid_t start_experiment(const std::string& plan, const std::string& out,
                                const char* grace) {
    const pid_t pid = fork();
    if (pid != 0) return pid;
    const int fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    if (grace == nullptr) {
      execl(CIMARL_BINARY, CIMARL_BINARY, "experiment", plan.c_str(), static_cast<char*>(nullptr));
    } else {
      execl(CIMARL_BINARY, CIMARL_BINARY, "experiment", plan.c_str(), "--grace", grace,
            static_cast<char*>(nullptr));
    }
    _exit(127);
  }
  std::string dir_;
};

std::string file_head(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<size_t>(in.gcount()));
  return s;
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

TEST_F(ExperimentCli, TinyPlanGivesResultsAndFiguresThenRedoesNothing) {
  const std::string plan = write("tiny.pbtxt", tiny_plan());
  auto r = run_cimarl("experiment " + plan);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 runs to do"), std::string::npos) << r.output;

  const std::string md = read_file(dir_ + "/docs/RESULTS.md");
  // Paper-form table: entry | seeds | coverage | vs | paper | paper vs | distance | ...
  const std::regex mean_std(R"(-?[0-9]+\.[0-9]{3} ± [0-9]+\.[0-9]{3})");
  for (const char* label : {"MADDPG (reference)", "DDPG"}) {
    const auto cells = table_row(md, "## sparse_spread (Table I)", label);
    ASSERT_GE(cells.size(), 10u) << label << "\n" << md;
    EXPECT_EQ(cells[1], "2") << label;
    EXPECT_TRUE(std::regex_match(cells[2], mean_std)) << cells[2];
    EXPECT_TRUE(std::regex_match(cells[6], mean_std)) << cells[6];
    EXPECT_NO_THROW((void)std::stod(cells[2]));
    EXPECT_NO_THROW((void)std::stod(cells[6]));
  }
  const auto ddpg = table_row(md, "## sparse_spread (Table I)", "DDPG");
  EXPECT_EQ(ddpg[4], "1.91");
  EXPECT_EQ(ddpg[5], "-16.23%");  // (1.91 - 2.28) / 2.28
  EXPECT_EQ(ddpg[9], "-50.88%");  // (0.57 - 0.86) / 0.57
  // Welch's t-test row: t, df and p all numbers (or n/a when both seeds agree exactly).
  const auto welch = table_row(md, "Welch's t-test", "DDPG");
  ASSERT_EQ(welch.size(), 7u) << md;
  EXPECT_NE(md.find("## Per-seed results"), std::string::npos);
  EXPECT_NE(md.find("--seed 2 --episodes 600 --set train.threads=1"), std::string::npos);
  EXPECT_NE(md.find("(figures/tiny_sparse_spread_return.png)"), std::string::npos) << md;

  const std::string png = dir_ + "/docs/figures/tiny_sparse_spread_return.png";
  const std::string svg = dir_ + "/docs/figures/tiny_sparse_spread_return.svg";
  EXPECT_EQ(file_head(png, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  const std::string svg_head = file_head(svg, 400);
  EXPECT_TRUE(svg_head.rfind("<?xml", 0) == 0 || svg_head.rfind("<svg", 0) == 0) << svg_head;
  EXPECT_NE(svg_head.find("<svg"), std::string::npos) << svg_head;
  // 600 logged rows per run, downsampled to at most ~500 points per line.
  std::ifstream dat(dir_ + "/docs/figures/tiny_sparse_spread_return.dat");
  std::vector<int> points(1, 0);
  for (std::string line; std::getline(dat, line);) {
    if (line.empty() && points.back() > 0) points.push_back(0);
    if (!line.empty() && line[0] != '#') ++points.back();
  }
  if (points.back() == 0) points.pop_back();
  ASSERT_EQ(points.size(), 2u);  // MADDPG, DDPG
  for (int n : points) {
    EXPECT_GE(n, 250);
    EXPECT_LE(n, 501);
  }
  for (const char* seed : {"1", "2"}) {
    const auto j = nlohmann::json::parse(
        read_file(dir_ + "/runs/sparse_spread/DDPG_s" + std::string(seed) + ".eval.json"));
    EXPECT_EQ(j["episodes"], 20);
    EXPECT_EQ(j["algorithm"], "ddpg");
  }

  // Second invocation: nothing to do, nothing touched.
  std::map<std::string, fs::file_time_type> before;
  for (const auto& e : fs::recursive_directory_iterator(dir_ + "/runs")) {
    before[e.path().string()] = fs::last_write_time(e.path());
  }
  r = run_cimarl("experiment " + plan);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("4 already done; 0 runs to do"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("start "), std::string::npos) << r.output;
  std::map<std::string, fs::file_time_type> after;
  for (const auto& e : fs::recursive_directory_iterator(dir_ + "/runs")) {
    after[e.path().string()] = fs::last_write_time(e.path());
  }
  EXPECT_EQ(before, after);

  // Without gnuplot: the results say so, the data and scripts are still written, exit 1.
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", "/nonexistent", 1);
  r = run_cimarl("experiment " + plan + " --results-only --results " + dir_ + "/nognuplot/R.md");
  setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("gnuplot is not installed"), std::string::npos) << r.output;
  EXPECT_NE(read_file(dir_ + "/nognuplot/R.md").find("No figure: gnuplot is not installed"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ + "/nognuplot/figures/tiny_sparse_spread_return.gp"));
  EXPECT_FALSE(fs::exists(dir_ + "/nognuplot/figures/tiny_sparse_spread_return.png"));
}

TEST_F(ExperimentCli, SigintStopsChildrenAndTheNextInvocationResumes) {
  const std::string plan = write("long.pbtxt", long_plan(3000));
  const std::string run = dir_ + "/runs/sparse_spread/DDPG_s1";
  const pid_t pid = start_experiment(plan, dir_ + "/first.out", nullptr);
  ASSERT_GE(pid, 0);
  // Interrupt as soon as training has logged its first row (episode 20 of 3000).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream csv(run + "/metrics.csv");
    std::string header, row;
    if (std::getline(csv, header) && std::getline(csv, row)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const std::string first = read_file(dir_ + "/first.out");
  ASSERT_TRUE(WIFEXITED(status)) << first;
  EXPECT_EQ(WEXITSTATUS(status), 130) << first;
  EXPECT_FALSE(fs::exists(run + ".eval.json")) << first;
  ASSERT_TRUE(fs::exists(run + "/checkpoints")) << first;  // saved on SIGINT
  EXPECT_NE(read_file(run + ".log").find("stop requested"), std::string::npos);

  const auto r = run_cimarl("experiment " + plan);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 runs to do (0 new, 1 to resume"), std::string::npos) << r.output;
  EXPECT_NE(read_file(run + ".log").find("train --resume " + run + " --episodes 3000"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(run + "/checkpoints/ckpt-0000003000.pb"));
  EXPECT_TRUE(fs::exists(run + ".eval.json"));
}

// A child that does not end on the stop's SIGINT (here stopped, SIGSTOP, so the signal stays
// pending) is killed after --grace: the experiment ends instead of waiting for ever.
TEST_F(ExperimentCli, AChildThatDoesNotStopIsKilledAfterTheGrace) {
  const std::string plan = write("long.pbtxt", long_plan(100000));
  const std::string run = dir_ + "/runs/sparse_spread/DDPG_s1";
  const pid_t pid = start_experiment(plan, dir_ + "/out", "0.5");
  ASSERT_GE(pid, 0);
  // The training child, once it has logged its first row.
  pid_t child = -1;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (child <= 0 && std::chrono::steady_clock::now() < deadline) {
    std::ifstream csv(run + "/metrics.csv");
    std::string header, row;
    if (std::getline(csv, header) && std::getline(csv, row)) {
      const std::string p = std::to_string(pid);
      std::ifstream children("/proc/" + p + "/task/" + p + "/children");
      children >> child;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GT(child, 0) << read_file(dir_ + "/out");
  ASSERT_EQ(kill(child, SIGSTOP), 0);
  kill(pid, SIGINT);
  int status = 0;
  pid_t ended = 0;
  const auto exit_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while ((ended = waitpid(pid, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < exit_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (ended != pid) {  // it waits on the stopped child: the bug this test is for
    kill(child, SIGKILL);
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    FAIL() << "experiment did not end after --grace; " << read_file(dir_ + "/out");
  }
  const std::string out = read_file(dir_ + "/out");
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 130) << out;
  EXPECT_NE(out.find("[experiment] killing 1 children (still running after --grace)"),
            std::string::npos)
      << out;
  EXPECT_EQ(kill(child, 0), -1);  // killed and reaped, not left stopped
}

TEST_F(ExperimentCli, AFailedRunIsReportedAndThePlanGoesOn) {
  // env.reward_variant is checked by `cimarl train` (the environment), not by the plan.
  const std::string plan =
      write("fail.pbtxt",
            tiny_plan("entry { label: \"Broken\" config: \"" + std::string(CIMARL_SOURCE_DIR) +
                      "/configs/ddpg_{scenario}.pbtxt\" set: \"env.reward_variant=bogus\" "
                      "seeds: 1 group: ABLATION }\n"));
  const auto r = run_cimarl("experiment " + plan);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const std::string log = dir_ + "/runs/sparse_spread/Broken_s1.log";
  EXPECT_NE(r.output.find("FAILED sparse_spread/Broken_s1: train exited with status 2; log " + log),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("unknown for sparse_spread"), std::string::npos) << r.output;  // tail
  EXPECT_NE(r.output.find("4 of 5 runs done, 1 failed"), std::string::npos) << r.output;
  const std::string md = read_file(dir_ + "/docs/RESULTS.md");
  const auto cells = table_row(md, "ablations", "Broken");
  ASSERT_GE(cells.size(), 3u) << md;
  EXPECT_EQ(cells[1], "n = 0 of 1 seeds");
}

TEST_F(ExperimentCli, PartialResultsSayWhatIsMissing) {
  // Results only, nothing run: every entry "n = 0 of 2 seeds", still a well-formed file.
  const std::string plan = write("tiny.pbtxt", tiny_plan());
  auto r = run_cimarl("experiment " + plan + " --results-only --results " + dir_ + "/R.md");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(dir_ + "/runs"));
  const std::string md = read_file(dir_ + "/R.md");
  const auto cells = table_row(md, "## sparse_spread", "DDPG");
  ASSERT_GE(cells.size(), 3u) << md;
  EXPECT_EQ(cells[1], "n = 0 of 2 seeds");
  EXPECT_EQ(cells[2], "not run");
  EXPECT_NE(md.find("0 of 4 runs finished (partial results)"), std::string::npos) << md;
}

TEST_F(ExperimentCli, DryRunListsRunsAndCommands) {
  const std::string plan = write("tiny.pbtxt", tiny_plan());
  const auto r = run_cimarl("experiment " + plan + " --dry-run --jobs 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("sparse_spread/DDPG_s2 [new]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eval " + dir_ + "/runs/sparse_spread/MADDPG_s1 --episodes 20"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("4 runs, 4 to do, 1 at a time"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ + "/runs"));
  EXPECT_FALSE(fs::exists(dir_ + "/docs"));
}

TEST_F(ExperimentCli, ShippedSmokePlanIsValid) {
  // The shipped plans' paths are relative to the repository root: run from there.
  const fs::path here = fs::current_path();
  fs::current_path(CIMARL_SOURCE_DIR);
  const auto r = run_cimarl("experiment configs/plans/smoke.pbtxt --dry-run --out " + dir_);
  fs::current_path(here);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("2 runs, 2 to do, 2 at a time"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--episodes 300"), std::string::npos) << r.output;
}

TEST_F(ExperimentCli, BadPlansAreRefusedNamingFileFieldAndValue) {
  struct Case {
    std::string text, expect;
  };
  const std::string good = tiny_plan();
  const Case cases[] = {
      {"nmae: \"x\"\n" + good, "no field named \"nmae\""},
      {good + "entry { label: \"MAAC\" config: \"" + dir_ + "/none_{scenario}.pbtxt\" seeds: 1 }",
       "entry[2] \"MAAC\" on task \"sparse_spread\": field config = \"" + dir_ +
           "/none_{scenario}.pbtxt\" (\"" + dir_ + "/none_sparse_spread.pbtxt\"): no such file"},
      {good + "entry { label: \"MAAC\" config: \"x\" }",
       "entry[2] \"MAAC\": field seeds = []: is empty: give at least one seed"},
      {good + "entry { label: \"DDPG\" config: \"x\" seeds: 1 }",
       "entry[2] \"DDPG\": field label = \"DDPG\": appears in two entries"},
      {good + "entry { label: \"X\" config: \"" + std::string(CIMARL_SOURCE_DIR) +
           "/configs/ddpg_{scenario}.pbtxt\" set: \"train.batch_sise=3\" seeds: 1 }",
       "no field 'batch_sise' in TrainConfig"},
      {good + "entry { label: \"X\" config: \"" + std::string(CIMARL_SOURCE_DIR) +
           "/configs/ddpg_sparse_domain.pbtxt\" seeds: 1 }",
       "its scenario is \"sparse_domain\", the task's \"sparse_spread\""},
      {std::regex_replace(good, std::regex("jobs: 2"), "jobs: 0"), "field jobs = 0: must be >= 1"},
      {good + "entry { label: \"Y\" config: \"x\" seeds: 1 reference: true }",
       "field entry.reference = 2 entries: exactly one entry must have reference: true"},
      {good + "include: \"" + dir_ + "/calibration.md\"",
       "field include = \"" + dir_ + "/calibration.md\": no such file"},
      {good + "link: \"" + dir_ + "/notes.md\"",
       "field link = \"" + dir_ + "/notes.md\": no such file"},
  };
  for (const auto& c : cases) {
    const std::string plan = write("bad.pbtxt", c.text);
    const auto r = run_cimarl("experiment " + plan);
    EXPECT_EQ(r.exit_code, 2) << c.text << "\n" << r.output;
    EXPECT_NE(r.output.find(plan + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << "expected: " << c.expect << "\n"
                                                          << r.output;
    EXPECT_FALSE(fs::exists(dir_ + "/runs"));
  }
}

}  // namespace
}  // namespace cimarl
