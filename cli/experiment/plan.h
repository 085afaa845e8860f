// Loading and checking an experiment plan (cli/proto/experiment.proto) and expanding it into
// runs: one per (task, entry, seed), each with its run directory and its commands.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/proto/experiment.pb.h"

namespace cimarl::experiment {

// Raised for every plan problem; the message names the plan file, the field and the value.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An extra evaluation of a run's final policy (Task.extra_eval).
struct ExtraEvalSpec {
  std::string label;
  std::vector<std::string> sets;  // `cimarl eval --set` values
};

// One training run and its evaluations.
struct RunSpec {
  int task = 0;   // index into Plan.task
  int entry = 0;  // index into Plan.entry
  int64_t seed = 0;
  int seed_rank = 0;  // position of seed in the entry's seed list
  std::string scenario;
  std::string label;
  std::string config;             // the config path with {scenario} replaced
  std::vector<std::string> sets;  // train.threads=1, then the plan's, task's, entry's
  int64_t episodes = 0;
  std::string dir;                         // <out>/<scenario>/<label slug>_s<seed>
  std::vector<ExtraEvalSpec> extra_evals;  // the task's

  std::string name() const;  // "<scenario>/<label slug>_s<seed>", for messages
  std::string log_path() const { return dir + ".log"; }
  // <dir>.eval.json; of an extra evaluation <dir>.eval.<label>.json.
  std::string eval_path(const std::string& extra_label = "") const {
    return dir + (extra_label.empty() ? ".eval.json" : ".eval." + extra_label + ".json");
  }
  std::string wall_path() const { return dir + ".wall.json"; }
};

// Command-line values that replace the plan's (empty / <= 0: keep the plan's).
struct PlanOverrides {
  std::string out;
  std::string results;
  int jobs = 0;
};

struct LoadedPlan {
  Plan plan;
  std::string path;     // the plan file
  std::string out;      // runs go under this directory
  std::string results;  // the Markdown results file
  int jobs = 2;
  std::vector<RunSpec> runs;  // task-major, then entry, then seed
};

// Parses a text-format plan; throws PlanError("<path>: line L, column C: ...").
Plan parse_plan_text(const std::string& text, const std::string& origin);

// Reads, checks and expands a plan. With `check_configs`, every config file is loaded, given
// its overrides and validated, and must be of the task's scenario.
LoadedPlan load_plan(const std::string& path, const PlanOverrides& overrides,
                     bool check_configs = true);

// "CIMADDPG no GCAM" -> "CIMADDPG_no_GCAM": the label as a file name.
std::string label_slug(const std::string& label);

// Argument vectors (without the program) of the three commands a run may need.
std::vector<std::string> train_args(const RunSpec& run);
std::vector<std::string> resume_args(const RunSpec& run);
// `extra`: -1 the plan's evaluation, k the run's extra_evals[k] (its --set values added).
std::vector<std::string> eval_args(const RunSpec& run, const Plan& plan, int extra = -1);

// Arguments joined for display, quoted where a shell would need it.
std::string shell_join(const std::vector<std::string>& args);

}  // namespace cimarl::experiment
