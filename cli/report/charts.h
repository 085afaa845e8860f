// The report's charts, chosen from a run's data (no drawing here; svg_chart.h draws).
//
// Learning curves: every metrics.csv column and every TensorBoard tag becomes a tag of the
// tb naming (tensorboard/tags.h): return and the scenario's metrics -> train/<name>,
// agentK/x -> train/agentK/x, intrinsic/x -> explore/x, eval/x stays, updates and wall_s ->
// system/<name>. Charts are grouped by the tag's first part (train, eval, explore, system,
// then the others by name); one chart per tag, except that the tags of agents 0..N-1 that
// differ only in "agentK" share one chart (one line per agent). Lines are labelled by their
// source (metrics.csv, tb/<role>); a TensorBoard line equal to the CSV's line of the same
// tag (same x, y within 1e-5 relative: the trainer and the learner write both) is left out.
// x is env steps everywhere (the CSV's env_steps column, the event steps; a worker's steps
// are its own). eval/* columns are taken only at rows where eval/episode changes (an
// evaluation happened), none while it is still 0; eval/episode itself is not drawn.
//
// System counters (status.jsonl, x = time_s): env steps/s and updates/s derived between
// consecutive lines, then each field, the fields of one object (policy_lag.*, dropped.*)
// and the *_restarts fields sharing a chart. A time_s that goes back starts a new launch
// (a resumed run): rates are not derived across it.
#pragma once

#include <string>
#include <vector>

#include "cli/report/run_data.h"

namespace cimarl::report {

struct Line {
  std::string label;
  std::vector<double> x, y;  // NaN in y breaks the line
};

struct Chart {
  std::string title;  // the tag, "train/agent*/critic_loss" for the agents' shared chart
  std::string x_label;
  std::vector<Line> lines;
};

struct ChartGroup {
  std::string name;  // "train", "eval", "explore", "system", ...
  std::vector<Chart> charts;
};

// The tag of a metrics.csv column (see above); "" for episode and env_steps (the x axes).
std::string csv_column_tag(const std::string& column);

std::vector<ChartGroup> learning_curves(const RunData& run);

// Per-second rates of a counter between consecutive status lines, at the later line's
// time; NaN across a new launch or a missing value.
std::vector<double> derived_rate(const StatusLog& log, const std::string& counter);

// The indices of the status fields in reading order: throughput (env_steps, episodes,
// updates, policy_version), policy lag, the learner's wait, replay, transitions, the
// episodes' numbers, drops, restarts, then the others as read; time_s left out.
std::vector<size_t> status_field_order(const StatusLog& log);

std::vector<Chart> status_charts(const StatusLog& log);

}  // namespace cimarl::report
