// The results file of a plan (Markdown): per task the paper-form table against the
// reference entry with Welch's t-tests (columns: the scenario's metrics, for the plan's
// evaluation and each extra one), learning speed (Task.speed_metric), the ablations,
// per-seed numbers, learning curves (gnuplot, PNG and SVG), the commands, the commit of the
// page and of the binaries that trained the runs, and the machine. Runs that have not
// finished are counted as missing ("n = 3 of 5 seeds"), never an error.
#pragma once

#include <string>

#include "cli/experiment/plan.h"

namespace cimarl::experiment {

struct ResultsReport {
  int runs_done = 0;
  int runs_total = 0;
  bool figures_ok = true;  // false: gnuplot missing or failed (said in the file too)
  std::string figures_problem;
};

ResultsReport write_results(const LoadedPlan& lp);

// The file name (no extension) of a task's learning-curve figure under <results dir>/figures:
// "<plan>_<scenario>_<column slug>" ("paper_sparse_spread_return",
// "turtlebot3_turtlebot3_nav_eval2_success_rate"), so that plans sharing a results folder
// never overwrite each other's figures. Ablation figures add "_ablation".
std::string figure_stem(const std::string& plan, const std::string& scenario,
                        const std::string& column);

// "-13.31%": difference / ref in percent, "n/a" for ref == 0.
std::string percent_text(double difference, double ref);

}  // namespace cimarl::experiment
