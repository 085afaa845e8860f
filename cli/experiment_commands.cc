// `cimarl experiment PLAN`: every run of a plan (tasks x entries x seeds) trained and
// evaluated by this binary as child processes, then one Markdown results file.
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "cli/experiment/plan.h"
#include "cli/experiment/results.h"
#include "cli/experiment/runner.h"
#include "cli/flag_checks.h"

namespace cimarl::cli {
namespace {

struct ExperimentArgs {
  std::string plan;
  std::string out;
  std::string results;
  int jobs = 0;
  double grace_s = experiment::kDefaultStopGraceS;
  bool dry_run = false;
  bool results_only = false;
};

void run_experiment(const ExperimentArgs& a, CommandContext& ctx) {
  experiment::PlanOverrides overrides;
  overrides.out = a.out;
  overrides.results = a.results;
  overrides.jobs = a.jobs;
  const experiment::LoadedPlan lp = experiment::load_plan(a.plan, overrides);
  if (a.dry_run) {
    experiment::print_dry_run(lp);
    ctx.exit_code = 0;
    return;
  }
  experiment::RunnerReport runs;
  if (!a.results_only) {
    runs = experiment::run_plan(lp, a.grace_s);
    if (runs.interrupted) {
      std::fprintf(stderr,
                   "[experiment] interrupted; results not written (--results-only writes "
                   "them from the finished runs)\n");
      ctx.exit_code = 130;
      return;
    }
  }
  const experiment::ResultsReport res = experiment::write_results(lp);
  std::fprintf(stderr, "[experiment] results of %d of %d runs in %s\n", res.runs_done,
               res.runs_total, lp.results.c_str());
  if (!res.figures_ok) std::fprintf(stderr, "[experiment] %s\n", res.figures_problem.c_str());
  ctx.exit_code = runs.failed > 0 || !res.figures_ok ? 1 : 0;
}

}  // namespace

void register_experiment_commands(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<ExperimentArgs>();
  CLI::App* cmd = app.add_subcommand(
      "experiment",
      "Train and evaluate every run of a plan (tasks x entries x seeds), a few at a time, then "
      "write the results (tables, t-tests, learning curves); finished runs are never redone");
  cmd->add_option("plan", args->plan, "Plan file (text format, cli/proto/experiment.proto)")
      ->required();
  cmd->add_option("--out", args->out, "Run directory (default: the plan's out)");
  cmd->add_option("--jobs", args->jobs, "Runs at a time (default: the plan's jobs, 2)")
      ->check(in_range(1, 64));
  cmd->add_option(
      "--results", args->results,
      "Markdown results file (default: the plan's results, else docs/results/<name>/RESULTS.md)");
  cmd->add_option("--grace", args->grace_s,
                  "Seconds between the SIGINT that Ctrl-C or SIGTERM sends the running children "
                  "(training saves a checkpoint) and the SIGKILL of those still running")
      ->capture_default_str()
      ->check(in_real_range(0.01, experiment::kMaxStopGraceS));
  cmd->add_flag("--dry-run", args->dry_run,
                "Print every run, its state and its commands; start nothing, write nothing");
  cmd->add_flag("--results-only", args->results_only,
                "Write the results from the finished runs; start no run");
  cmd->callback([args, &ctx] { run_experiment(*args, ctx); });
}

}  // namespace cimarl::cli
