// The report page: one self-contained HTML document (inline CSS and SVG; no script, no
// link, image or font fetched from anywhere). Sections, in order:
//   summary        what the run directory holds (files, rows, roles, checkpoints)
//   final numbers  the last metrics.csv row, each cell as the CSV writes it
//   evaluation     the last periodic evaluation (eval/* of that row), each evaluation JSON
//                  file, the report's own evaluation (mean and std per metric, printed as
//                  `cimarl eval --json` prints them: 6 significant digits) and the episodes
//                  drawn
//   learning curves  the charts of charts.h by group
//   system counters  status.jsonl: last, min, mean and max of each field and of the
//                  derived rates, then its charts
//   config         config.pbtxt, escaped
//   notes          damage tolerated while reading
#pragma once

#include <string>

#include "cli/report/run_data.h"
#include "cli/report/run_evaluation.h"

namespace cimarl::report {

struct PageOptions {
  const RunEvaluation* evaluation = nullptr;  // the report's own; nullptr: none
  std::string evaluation_note;  // why there is none (shown instead), when evaluation is null
};

std::string report_html(const RunData& run, const PageOptions& options);

// Integers in full ("7500"), other numbers with 6 significant digits ("-175.47",
// "0.0512346"), "-" for NaN.
std::string format_number(double v);

}  // namespace cimarl::report
