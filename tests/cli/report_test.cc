// `cimarl report` and its library: the page of a short particle run holds the run's final
// numbers and the evaluation's, is self-contained and draws SVG; status.jsonl counters;
// ticks, labels and the merging of repeated rows; bad run directories refused by name.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <regex>
#include <string>

#include <gtest/gtest.h>

#include "cli/report/charts.h"
#include "cli/report/html_page.h"
#include "cli/report/run_data.h"
#include "cli/report/run_evaluation.h"
#include "cli/report/svg_chart.h"
#include "common/files.h"
#include "tests/support/cli_dir_test.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::last_line;
using testing::run_cimarl;

using Report = testing::CliDirTest;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  size_t begin = 0;
  for (size_t comma; (comma = line.find(',', begin)) != std::string::npos; begin = comma + 1) {
    cells.push_back(line.substr(begin, comma - begin));
  }
  cells.push_back(line.substr(begin));
  return cells;
}

std::string numeric_cell(const std::string& value) {
  return "<td class=\"num\">" + value + "</td>";
}

// The text of `"key": value` in a line of `cimarl eval --json`.
std::string json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  const std::regex re("\"" + key + "\": ([^,}]+)");
  return std::regex_search(json, m, re) ? m[1].str() : "?";
}

TEST_F(Report, PageOfATrainedRunHoldsItsNumbersAndIsSelfContained) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
  const std::string run = dir_ + "/run";
  auto r = run_cimarl("train " + cfg + " --episodes 200 --seed 4 --out " + run +
                      " --set train.batch_size=64 --set train.warmup_transitions=200"
                      " --set train.checkpoint_every_episodes=100 --set train.log_every_episodes=20"
                      " --set train.eval_every_episodes=100 --set train.eval_during_episodes=10"
                      " --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cimarl("report " + run + " --eval-episodes 20 --render-episodes 1 --seed 7");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + run + "/report.html"), std::string::npos) << r.output;
  const std::string html = read_file(run + "/report.html");

  // The last CSV row, cell by cell, as the page shows it (periodic eval/* included).
  const std::string csv = read_file(run + "/metrics.csv");
  const std::vector<std::string> header = split(csv.substr(0, csv.find('\n')));
  const std::vector<std::string> last = split(last_line(csv));
  ASSERT_EQ(header.size(), last.size());
  ASSERT_EQ(last[0], "200");
  for (size_t c = 0; c < header.size(); ++c) {
    EXPECT_NE(html.find("<td>" + header[c] + "</td>" + numeric_cell(last[c])), std::string::npos)
        << header[c] << " = " << last[c];
  }
  EXPECT_NE(html.find("Last periodic evaluation eval/* (metrics.csv, training episode 200)"),
            std::string::npos);

  // The report's evaluation: the numbers `cimarl eval` prints for the same episodes.
  r = run_cimarl("eval " + run + " --episodes 20 --seed 7 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string json = last_line(r.output);
  for (const char* metric : {"coverage", "distance"}) {
    const std::string row = "<td>" + std::string(metric) + "</td>" +
                            numeric_cell(json_number(json, std::string(metric) + "_mean")) +
                            numeric_cell(json_number(json, std::string(metric) + "_std"));
    EXPECT_NE(html.find(row), std::string::npos) << row;
  }
  EXPECT_NE(html.find("<td>return</td>" + numeric_cell(json_number(json, "return_mean"))),
            std::string::npos)
      << json;

  // Charts, the drawn episode, the config; nothing fetched, no script.
  EXPECT_NE(html.find("<svg class=\"chart\""), std::string::npos);
  EXPECT_NE(html.find("train/return"), std::string::npos);
  EXPECT_NE(html.find("train/agent*/critic_loss"), std::string::npos);
  EXPECT_NE(html.find("system/env_steps_per_s"), std::string::npos);
  EXPECT_NE(html.find("eval/coverage"), std::string::npos);
  EXPECT_NE(html.find("<div class=\"episodes\">\n<svg"), std::string::npos);
  EXPECT_NE(html.find("scenario: &quot;simple_spread&quot;"), std::string::npos);
  EXPECT_FALSE(std::regex_search(
      html, std::regex(R"((src|href)\s*=\s*["']?\s*(https?:)?//)", std::regex::icase)));
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);

  // --out elsewhere, no evaluation.
  r = run_cimarl("report " + run + " --out " + dir_ +
                 "/page.html --eval-episodes 0 "
                 "--render-episodes 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(read_file(dir_ + "/page.html").find("No evaluation by this report"), std::string::npos);
}

TEST_F(Report, StatusCountersOfALaunchRunAreTabledAndCharted) {
  write("run/config.pbtxt", "scenario: \"simple_spread\"\nalgorithm: \"maddpg\"\n");
  const std::string line1 =
      R"({"time_s":1.0,"env_steps":1000,"updates":10,"policy_lag":{"p50":1,"p90":3,"max":5},)"
      R"("dropped":{"bad_size":0},"worker_restarts":0,"pids":{"learner":11,"workers":[12]}})";
  const std::string line2 =
      R"({"time_s":2.0,"env_steps":3000,"updates":40,"policy_lag":{"p50":2,"p90":4,"max":7},)"
      R"("dropped":{"bad_size":2},"worker_restarts":1,"pids":{"workers":[13]}})";
  write("run/status.jsonl", line1 + "\n" + line2 + "\n{\"time_s\":3");  // killed mid-line
  const auto r = run_cimarl("report " + dir_ + "/run");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string html = read_file(dir_ + "/run/report.html");
  // field | last | min | mean | max
  EXPECT_NE(html.find("<td>env_steps per s (derived)</td>" + numeric_cell("2000") +
                      numeric_cell("2000") + numeric_cell("2000") + numeric_cell("2000")),
            std::string::npos);
  EXPECT_NE(html.find("<td>updates per s (derived)</td>" + numeric_cell("30")), std::string::npos);
  EXPECT_NE(html.find("<td>policy_lag.p90</td>" + numeric_cell("4") + numeric_cell("3") +
                      numeric_cell("3.5") + numeric_cell("4")),
            std::string::npos);
  EXPECT_NE(html.find("<td>dropped.bad_size</td>" + numeric_cell("2")), std::string::npos);
  EXPECT_NE(html.find("<td>worker_restarts</td>" + numeric_cell("1")), std::string::npos);
  EXPECT_EQ(html.find("pids"), std::string::npos);
  EXPECT_NE(html.find("incomplete last line skipped"), std::string::npos);
  EXPECT_NE(html.find("No checkpoint in"), std::string::npos);
  EXPECT_NE(html.find("<title>policy_lag</title>"), std::string::npos);
}

TEST_F(Report, BadRunDirectoriesAndArgumentsAreRefused) {
  auto r = run_cimarl("report " + dir_ + "/nothing_here");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(dir_ + "/nothing_here: no such directory"), std::string::npos)
      << r.output;
  make_dirs(dir_ + "/empty");
  r = run_cimarl("report " + dir_ + "/empty");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(dir_ + "/empty: not a run directory"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/empty/report.html"));

  write("csv/metrics.csv", "episode,env_steps,return\n10,250,-3.5\n20,500,abc\n30,750,-2\n");
  r = run_cimarl("report " + dir_ + "/csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(dir_ + "/csv/metrics.csv: line 3: column return is not a number"),
            std::string::npos)
      << r.output;
  write("cells/metrics.csv", "episode,env_steps,return\n10,250\n");
  r = run_cimarl("report " + dir_ + "/cells");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("metrics.csv: line 2: 2 cells, the header has 3"), std::string::npos)
      << r.output;
  write("status/status.jsonl", "{\"time_s\":1}\nnot json\n{\"time_s\":2}\n");
  r = run_cimarl("report " + dir_ + "/status");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(dir_ + "/status/status.jsonl: line 2: not a JSON object"),
            std::string::npos)
      << r.output;
  write("ok/metrics.csv", "episode,env_steps,return\n10,250,-3.5\n");
  r = run_cimarl("report " + dir_ + "/ok --eval-episodes -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--eval-episodes: -1 is not allowed, must be >= 0"), std::string::npos)
      << r.output;
  r = run_cimarl("report " + dir_ + "/ok --out " + dir_ + "/no/such/dir/page.html");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find(dir_ + "/no/such/dir/page.html"), std::string::npos) << r.output;
  r = run_cimarl("report");
  EXPECT_NE(r.exit_code, 0);
  r = run_cimarl("report --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"Usage", "--out", "--eval-episodes", "--render-episodes", "--seed"}) {
    EXPECT_NE(r.output.find(option), std::string::npos) << option << ": " << r.output;
  }
}

// Links planted in a run folder: the report neither writes through one (report.html.tmp ->
// victim) nor reads through one that leaves the folder (config.pbtxt -> a key), and no error
// quotes what such a link points to.
TEST_F(Report, PlantedLinksAreNeitherWrittenNorReadThrough) {
  const std::string secret = "-----BEGIN EC PRIVATE KEY----- not for the page";
  const std::string key = write("elsewhere/key.pem", secret + "\n");
  const std::string victim = write("elsewhere/victim.txt", "victim\n");
  write("run/metrics.csv", "episode,env_steps,return\n10,250,-3.5\n");
  std::filesystem::create_symlink(victim, dir_ + "/run/report.html.tmp");
  auto r = run_cimarl("report " + dir_ + "/run --eval-episodes 0 --render-episodes 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(read_file(victim), "victim\n");
  EXPECT_FALSE(std::filesystem::is_symlink(dir_ + "/run/report.html"));

  std::filesystem::create_symlink(key, dir_ + "/run/config.pbtxt");
  r = run_cimarl("report " + dir_ + "/run --eval-episodes 0 --render-episodes 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(dir_ + "/run/config.pbtxt: leads out of " + dir_ + "/run"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(read_file(dir_ + "/run/report.html").find("PRIVATE KEY"), std::string::npos);
  std::filesystem::remove(dir_ + "/run/config.pbtxt");

  // A link to a file that is not the format's: the message names the file, never its bytes.
  write("run/metrics.csv", secret + "\n");
  r = run_cimarl("report " + dir_ + "/run --eval-episodes 0 --render-episodes 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("metrics.csv: line 1: not a metrics.csv header"), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("PRIVATE"), std::string::npos) << r.output;
  write("run/metrics.csv", "episode,env_steps,return\n10,250,-3.5\n");
  write("run/status.jsonl", secret + "\n{}\n");
  r = run_cimarl("report " + dir_ + "/run --eval-episodes 0 --render-episodes 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(r.output.find("PRIVATE"), std::string::npos) << r.output;

  // tb/ linked out of the run.
  std::filesystem::remove(dir_ + "/run/status.jsonl");
  make_dirs(dir_ + "/elsewhere/tb/train");
  std::filesystem::create_symlink(dir_ + "/elsewhere/tb", dir_ + "/run/tb");
  r = run_cimarl("report " + dir_ + "/run --eval-episodes 0 --render-episodes 0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("leads out of"), std::string::npos) << r.output;
}

TEST(ReportCharts, TicksAreRoundNumbersCoveringTheRange) {
  const report::Ticks t = report::nice_ticks(0, 7500, 5);
  EXPECT_EQ(t.step, 2000);
  EXPECT_EQ(t.values, (std::vector<double>{0, 2000, 4000, 6000, 8000}));
  const report::Ticks n = report::nice_ticks(-0.23, 0.11, 5);
  EXPECT_DOUBLE_EQ(n.step, 0.1);
  EXPECT_NEAR(n.values.front(), -0.3, 1e-12);
  EXPECT_NEAR(n.values.back(), 0.2, 1e-12);
  EXPECT_EQ(report::tick_label(12000, 2000), "12k");
  EXPECT_EQ(report::tick_label(2500000, 500000), "2.5M");
  EXPECT_EQ(report::tick_label(4000, 1000), "4000");
  EXPECT_EQ(report::tick_label(0.05, 0.01), "0.05");
  EXPECT_EQ(report::tick_label(-2, 1), "-2");
  EXPECT_EQ(report::tick_label(0, 10000), "0");
  EXPECT_EQ(report::tick_label(-1e-17, 0.1), "0.0");
  // Two values one ulp apart (a metric averaged in two orders) or 0 and a subnormal: a few
  // ticks, not an endless loop (`cimarl report` ran out of memory on such a column).
  EXPECT_LE(report::nice_ticks(0.25, std::nextafter(0.25, 1.0), 5).values.size(), 2u);
  EXPECT_LE(report::nice_ticks(0.0, 5e-324, 5).values.size(), 2u);
  EXPECT_LE(report::nice_ticks(1e17, 1e17 + 64, 5).values.size(), 2u);
}

TEST(ReportCharts, RepeatedRowsKeepTheirLaterValues) {
  EXPECT_EQ(report::latest_indices({10, 20, 30, 20, 30, 40}), (std::vector<size_t>{0, 3, 4, 5}));
  EXPECT_EQ(report::latest_indices({1, 2, 3}), (std::vector<size_t>{0, 1, 2}));
  EXPECT_TRUE(report::latest_indices({}).empty());
}

TEST(ReportCharts, CsvColumnsGroupByTagAndAgentsShareACharts) {
  report::RunData run;
  report::MetricsTable t;
  t.columns = {"episode",
               "env_steps",
               "updates",
               "return",
               "agent0/q",
               "agent1/q",
               "intrinsic/global_raw",
               "eval/episode",
               "eval/coverage"};
  t.rows = {{10, 250, 0, -5, 1, 2, 0.5, 0, 0},
            {20, 500, 3, -4, 1.5, 2.5, 0.4, 20, 0.3},
            {30, 750, 6, -3, 2, 3, 0.3, 20, 0.3}};
  run.metrics = t;
  const std::vector<report::ChartGroup> groups = report::learning_curves(run);
  std::vector<std::string> names;
  names.reserve(groups.size());

  for (const auto& g : groups) names.push_back(g.name);
  EXPECT_EQ(names, (std::vector<std::string>{"train", "eval", "explore", "system"}));
  ASSERT_EQ(groups[0].charts.size(), 2u);
  EXPECT_EQ(groups[0].charts[1].title, "train/agent*/q");
  ASSERT_EQ(groups[0].charts[1].lines.size(), 2u);
  EXPECT_EQ(groups[0].charts[1].lines[1].label, "metrics.csv agent1");
  // eval/coverage: one point, at the row where evaluation 20 first appears.
  ASSERT_EQ(groups[1].charts.size(), 1u);
  EXPECT_EQ(groups[1].charts[0].lines[0].x, (std::vector<double>{500}));
  EXPECT_EQ(groups[2].charts[0].title, "explore/global_raw");
  EXPECT_EQ(report::csv_column_tag("wall_s"), "system/wall_s");
  EXPECT_EQ(report::csv_column_tag("env_steps"), "");
  const std::string svg = report::chart_svg(groups[0].charts[1]);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  EXPECT_NE(svg.find(">metrics.csv agent1</text>"), std::string::npos);
}

// The second evaluation schedule (eval2/*, every 500 episodes) is charted like eval/*: one
// point per evaluation at the row where it first appears, not a step on every row.
TEST(ReportCharts, EachEvaluationScheduleGivesOnePointPerEvaluation) {
  report::RunData run;
  report::MetricsTable t;
  t.columns = {"episode",       "env_steps",         "return", "eval/episode", "eval/success_rate",
               "eval2/episode", "eval2/success_rate"};
  t.rows = {{100, 1000, 0, 0, 0, 0, 0},
            {200, 2000, 1, 0, 0, 200, 0.4},
            {300, 3000, 2, 0, 0, 200, 0.4},
            {400, 4000, 3, 400, 0.5, 400, 0.6},
            {500, 5000, 4, 400, 0.5, 400, 0.6}};
  t.last_row_text = {"500", "5000", "4", "400", "0.5", "400", "0.6"};
  run.metrics = t;
  const std::vector<report::ChartGroup> groups = report::learning_curves(run);
  std::vector<std::string> names;
  names.reserve(groups.size());
  for (const auto& g : groups) names.push_back(g.name);
  ASSERT_EQ(names, (std::vector<std::string>{"train", "eval", "eval2"}));
  ASSERT_EQ(groups[2].charts.size(), 1u);  // eval2/episode itself is no chart
  EXPECT_EQ(groups[2].charts[0].title, "eval2/success_rate");
  EXPECT_EQ(groups[2].charts[0].lines[0].x, (std::vector<double>{2000, 4000}));
  EXPECT_EQ(groups[2].charts[0].lines[0].y, (std::vector<double>{0.4, 0.6}));
  EXPECT_EQ(groups[1].charts[0].lines[0].x, (std::vector<double>{4000}));
}

TEST(ReportCharts, RatesAreNotDerivedAcrossANewLaunch) {
  report::StatusLog log;
  log.fields = {"time_s", "env_steps"};
  log.rows = {{1, 100}, {2, 300}, {1, 50}, {3, 450}};
  const std::vector<double> rate = report::derived_rate(log, "env_steps");
  ASSERT_EQ(rate.size(), 4u);
  EXPECT_TRUE(std::isnan(rate[0]));
  EXPECT_EQ(rate[1], 200);
  EXPECT_TRUE(std::isnan(rate[2]));
  EXPECT_EQ(rate[3], 200);
}

TEST(ReportPage, NumbersAndTextAreFormattedForThePage) {
  EXPECT_EQ(report::format_number(7500), "7500");
  EXPECT_EQ(report::format_number(-175.47), "-175.47");
  EXPECT_EQ(report::format_number(0.05123456), "0.0512346");
  EXPECT_EQ(report::format_number(std::nan("")), "-");
  EXPECT_EQ(report::xml_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
  const std::string svg = report::inline_svg(
      "<?xml version=\"1.0\"?>\n<svg><g id=\"glyph-0-1\"/><use xlink:href=\"#glyph-0-1\"/>"
      "<g clip-path=\"url(#clip-1)\"/></svg>",
      "e0-");
  EXPECT_EQ(svg,
            "<svg><g id=\"e0-glyph-0-1\"/><use xlink:href=\"#e0-glyph-0-1\"/>"
            "<g clip-path=\"url(#e0-clip-1)\"/></svg>");
}

}  // namespace
}  // namespace cimarl
