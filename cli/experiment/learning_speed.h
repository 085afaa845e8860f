// Learning speed as numbers (issue 18): per run, the first episode at which a curve reaches a
// level, and the area under the curve divided by its episode span; and the grid that lets
// the curves of several seeds be averaged point by point.
#pragma once

#include <cstdint>
#include <vector>

#include "cli/experiment/run_files.h"

namespace cimarl::experiment {

struct LearningSpeed {
  bool has_curve = false;  // false: no point (no column, no evaluation yet); the rest is 0
  bool reached = false;
  // Reached: the episode of the first point with value >= level. Not reached: the episode
  // of the curve's last point, a censored value (the level comes later, if at all).
  int64_t episodes_to_level = 0;
  // Trapezoidal area under the curve from its first to its last point, divided by that
  // episode span: the curve's mean level (one point: its value).
  double normalised_auc = 0;
};

// `curve` sorted by episode (as read_curve returns it).
LearningSpeed learning_speed(const std::vector<CurvePoint>& curve, double level);

// The curve's points moved down to the multiple of `period` (the run's logging or evaluation
// period, logging_period) they were logged for, the first one of each multiple kept: rows
// and evaluations happen at the first episode count >= k x period, which is k x period plus
// a few where episodes end at different steps (TurtleBot3), so that the runs of several
// seeds average at the same x. `period` <= 1: the curve as it is.
std::vector<CurvePoint> on_logging_grid(const std::vector<CurvePoint>& curve, int64_t period);

}  // namespace cimarl::experiment
