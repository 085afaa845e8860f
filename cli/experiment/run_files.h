// What a run's files say: <dir>/checkpoints/ckpt-<episodes>.pb, <dir>/metrics.csv,
// <dir>/trained_by.jsonl, <dir>.eval.json (the last line of `cimarl eval --json`; of an extra
// evaluation <dir>.eval.<label>.json) and <dir>.wall.json (wall time).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/experiment/plan.h"

namespace cimarl::experiment {

enum class RunStatus {
  kDone,      // every evaluation JSON exists (or the plan's does and there is no checkpoint
              // left to run the task's extra evaluations on)
  kEvaluate,  // trained to the task's episodes (or evaluated), an evaluation missing
  kResume,    // holds a checkpoint short of the task's episodes
  kNew,       // nothing usable yet
};

const char* to_string(RunStatus s);

RunStatus run_status(const RunSpec& run);

// The evaluations of a run without a JSON yet, in the order they are run: -1 the plan's,
// k the run's extra_evals[k].
std::vector<int> missing_evals(const RunSpec& run);

// Episodes of the newest checkpoint in the run directory; -1 without one.
int64_t latest_checkpoint_episodes(const std::string& run_dir);

// `episode` of the last row of <dir>/metrics.csv; 0 without one.
int64_t last_logged_episode(const std::string& run_dir);

// One point per logged row: training episodes and the column's value (e.g. "return": the
// mean return of the last logged episodes). A column "P/x" of a periodic evaluation, with a
// "P/episode" column beside it (eval/, eval2/), gives one point per evaluation instead, at
// the episode it was made (rows before the first evaluation, P/episode 0, give none).
// Rows logged twice (a run resumed from an earlier checkpoint) keep the later value.
struct CurvePoint {
  int64_t episode = 0;
  double value = 0;
};
std::vector<CurvePoint> read_curve(const std::string& run_dir, const std::string& column);

// The period in episodes at which `column` is written, from <run>/config.pbtxt:
// train.eval_every_episodes for eval/*, eval2_every_episodes for eval2/*,
// log_every_episodes for the rest; 0 when the run has no readable config.
int64_t logging_period(const std::string& run_dir, const std::string& column);

// One metric of an evaluation: `M_mean` and `M_std` of `cimarl eval --json`.
struct EvalMetric {
  std::string name;
  double mean = 0, std = 0;
};

struct EvalResult {
  std::vector<EvalMetric> metrics;  // the scenario's, in the JSON's order
  double return_mean = 0;
  int64_t episodes = 0;
  std::string scenario, algorithm;

  const EvalMetric* metric(const std::string& name) const;  // nullptr if absent
};

// Parses one line of `cimarl eval --json`; throws std::runtime_error naming `origin`.
EvalResult parse_eval_json(const std::string& line, const std::string& origin);
// The plan's evaluation (`extra` -1) or extra_evals[extra] of a run; nullopt when its JSON
// is not there (yet).
std::optional<EvalResult> read_eval(const RunSpec& run, int extra = -1);

// "coverage 0.512, distance 1.234": an evaluation's means, for progress lines.
std::string describe_eval(const EvalResult& r);

// The binaries that trained a run, from <run>/trained_by.jsonl (one line per training
// invocation, common/build_info.h); empty for a run trained before it was written.
struct BuildRecord {
  std::string commit, describe, command;
};
std::vector<BuildRecord> read_trained_by(const std::string& run_dir);

// Wall-clock seconds spent on a run over all invocations.
struct WallTime {
  double train_s = 0;
  double eval_s = 0;
};
WallTime read_wall(const RunSpec& run);
void add_wall(const RunSpec& run, double train_s, double eval_s);

// "1h05m", "3m07s", "42s" ("?" for a negative time): run times in progress and results.
std::string duration_text(double seconds);

}  // namespace cimarl::experiment
