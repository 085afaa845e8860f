// What a run's files say: <dir>/checkpoints/ckpt-<episodes>.pb, <dir>/metrics.csv,
// <dir>.eval.json (the last line of `cimarl eval --json`) and <dir>.wall.json (wall time).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/experiment/plan.h"

namespace cimarl::experiment {

enum class RunStatus {
  kDone,      // the evaluation JSON exists
  kEvaluate,  // trained to the task's episodes, not evaluated
  kResume,    // holds a checkpoint short of the task's episodes
  kNew,       // nothing usable yet
};

const char* to_string(RunStatus s);

RunStatus run_status(const RunSpec& run);

// Episodes of the newest checkpoint in the run directory; -1 without one.
int64_t latest_checkpoint_episodes(const std::string& run_dir);

// `episode` of the last row of <dir>/metrics.csv; 0 without one.
int64_t last_logged_episode(const std::string& run_dir);

// One point per logged row: training episodes and mean return of the last logged episodes.
// Rows logged twice (a run resumed from an earlier checkpoint) keep the later value.
struct CurvePoint {
  int64_t episode = 0;
  double value = 0;
};
std::vector<CurvePoint> read_curve(const std::string& run_dir, const std::string& column);

struct EvalResult {
  double coverage_mean = 0, coverage_std = 0;
  double distance_mean = 0, distance_std = 0;
  double return_mean = 0;
  int64_t episodes = 0;
  std::string scenario, algorithm;
};

// Parses one line of `cimarl eval --json`; throws std::runtime_error naming `origin`.
EvalResult parse_eval_json(const std::string& line, const std::string& origin);
std::optional<EvalResult> read_eval(const RunSpec& run);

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
