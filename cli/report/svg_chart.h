// One chart as an inline SVG element (no XML prolog, no external reference), sized in CSS
// pixels:
//
//   +------------------------------------------+  top: title band (kTitle px)
//   | title                                    |
//   |  y ticks |  plot area: lines             |  left: y tick labels (kLeft px)
//   |          +---------------------------    |
//   |             x ticks, x label             |  bottom: kBottom px
//   | legend: one swatch and label per line    |  a row of kLegendRow px per 2 lines
//   +------------------------------------------+
//
// Axis ranges: the finite values of all lines, widened to whole tick steps; a flat range
// [v, v] becomes [v - d, v + d] with d = max(1, |v|) / 10. Ticks (nice_ticks) are multiples
// of a step of 1, 2 or 5 times a power of ten, the one giving closest to `target` ticks.
// Mapping: px = left + (x - x0) / (x1 - x0) * plot_width, py = top + (y1 - y) / (y1 - y0) *
// plot_height. Lines of more than kMaxPoints points keep every k-th (and the last) point.
// A NaN or infinite y breaks the line; a one-point line is a dot.
#pragma once

#include <string>
#include <vector>

#include "cli/report/charts.h"

namespace cimarl::report {

struct ChartStyle {
  int width = 380, height = 230;  // the chart without its legend
};

// Ticks covering [lo, hi]: the first <= lo, the last >= hi, all multiples of the step.
struct Ticks {
  double step = 1;
  std::vector<double> values;
};
Ticks nice_ticks(double lo, double hi, int target);

// A tick's label: shortest decimals for the step, k/M/G for thousands and up
// ("12.5k", "3M", "0.05", "-2").
std::string tick_label(double value, double step);

std::string chart_svg(const Chart& chart, const ChartStyle& style = {});

// Text for XML (&, <, >, ", ').
std::string xml_escape(const std::string& text);

}  // namespace cimarl::report
