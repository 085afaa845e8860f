// The results file of a plan (Markdown): per task the paper-form table against the
// reference entry with Welch's t-tests, the ablations, per-seed numbers, learning curves
// (gnuplot, PNG and SVG), the commands, the commit and the machine. Runs that have not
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

// "-13.31%": difference / ref in percent, "n/a" for ref == 0.
std::string percent_text(double difference, double ref);

}  // namespace cimarl::experiment
