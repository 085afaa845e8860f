// `cimarl report RUN_DIR`: one self-contained HTML page of a run (cli/report/).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "cli/report/html_page.h"
#include "cli/report/run_data.h"
#include "cli/report/run_evaluation.h"
#include "common/files.h"

namespace cimarl::cli {
namespace {

struct ReportArgs {
  std::string run_dir;
  std::string out;
  report::EvaluationOptions eval;
  int64_t seed = 12345;
};

void run_report(ReportArgs a, CommandContext& ctx) {
  // Counts and the seed are range-checked by the parser (cli/flag_checks.h).
  a.eval.seed = static_cast<uint64_t>(a.seed);
  const report::RunData run = report::load_run(a.run_dir);
  for (const std::string& n : run.notes) spdlog::warn("report: {}", n);
  report::PageOptions page;
  report::RunEvaluation evaluation;
  if (a.eval.episodes == 0 && a.eval.render_episodes == 0) {
    page.evaluation_note = "No evaluation by this report (--eval-episodes 0 --render-episodes 0).";
  } else if (run.checkpoints.empty()) {
    page.evaluation_note = "No checkpoint in " + run.dir + "/checkpoints/: nothing to evaluate.";
    spdlog::warn("report: {}", page.evaluation_note);
  } else {
    evaluation = report::evaluate_run(run.dir, a.eval);
    page.evaluation = &evaluation;
  }
  const std::string out = a.out.empty() ? run.dir + "/report.html" : a.out;
  const std::string html = report::report_html(run, page);
  write_file_atomic(out, html);
  std::printf("wrote %s (%zu bytes)", out.c_str(), html.size());
  if (page.evaluation != nullptr && evaluation.evaluated) {
    std::printf("; evaluated %s over %d episodes: %s", evaluation.checkpoint.c_str(),
                evaluation.result.episodes, describe_metrics(evaluation.result).c_str());
  }
  std::printf("\n");
  ctx.exit_code = 0;
}

}  // namespace

void register_report_commands(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Write one self-contained HTML page of a run directory: learning curves (metrics.csv, "
      "tb/), the final numbers and evaluations, launch's status.jsonl counters, the config");
  cmd->add_option("run_dir", args->run_dir, "Run directory (of cimarl train or cimarl launch)")
      ->required();
  cmd->add_option("--out", args->out, "The HTML file (default RUN_DIR/report.html)");
  cmd->add_option("--eval-episodes", args->eval.episodes,
                  "Test episodes of the latest checkpoint evaluated for the page, as cimarl eval "
                  "(0: none)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--render-episodes", args->eval.render_episodes,
                  "Test episodes drawn on the page, as cimarl render (0: none)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--seed", args->seed, "Seed of the test episodes (as cimarl eval's)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->callback([args, &ctx] { run_report(*args, ctx); });
}

}  // namespace cimarl::cli
