// Runs the unfinished runs of a plan, `jobs` at a time, as child processes of the cimarl
// binary: train (or resume), then evaluate. Reports progress on stderr; SIGINT/SIGTERM stop
// the children with SIGINT (training saves a checkpoint) so that the next invocation resumes,
// and SIGKILL those still running after a grace period (or at another signal).
#pragma once

#include "cli/experiment/plan.h"

namespace cimarl::experiment {

struct RunnerReport {
  int finished = 0;  // runs finished in this invocation
  int failed = 0;    // runs whose train or eval exited non-zero
  bool interrupted = false;
};

// Default seconds between the SIGINT of a stop and the SIGKILL (`experiment --grace`): long
// enough for a training child to finish a periodic evaluation and save its checkpoint.
constexpr double kDefaultStopGraceS = 300;
constexpr double kMaxStopGraceS = 3600;

// Runs everything in `lp.runs` that has no evaluation yet.
RunnerReport run_plan(const LoadedPlan& lp, double grace_s = kDefaultStopGraceS);

// Prints every run, its status and the command it would run next (nothing is started).
void print_dry_run(const LoadedPlan& lp);

}  // namespace cimarl::experiment
