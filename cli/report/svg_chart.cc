#include "cli/report/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace cimarl::report {
namespace {

constexpr double kTitle = 22, kLeft = 52, kRight = 12, kBottom = 36, kLegendRow = 16;
constexpr size_t kMaxPoints = 800;
constexpr const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf"};

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

// A flat or empty range made drawable.
Range widened(Range r) {
  if (r.empty()) return {0, 1};
  if (r.hi == r.lo) {
    const double d = std::max(1.0, std::abs(r.lo)) / 10;
    return {r.lo - d, r.hi + d};
  }
  return r;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", v);
  return buf;
}

struct Frame {
  double left, top, width, height;  // the plot area
  double x0, x1, y0, y1;            // data at its edges
  double px(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double py(double y) const { return top + (y1 - y) / (y1 - y0) * height; }
};

void axes(const Frame& f, const Ticks& xt, const Ticks& yt, const std::string& x_label,
          std::string* svg) {
  std::string& s = *svg;
  s += "<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\">";
  for (double v : yt.values) {
    s += "<line x1=\"" + num(f.left) + "\" y1=\"" + num(f.py(v)) + "\" x2=\"" +
         num(f.left + f.width) + "\" y2=\"" + num(f.py(v)) + "\"/>";
  }
  s += "</g><rect x=\"" + num(f.left) + "\" y=\"" + num(f.top) + "\" width=\"" + num(f.width) +
       "\" height=\"" + num(f.height) + "\" fill=\"none\" stroke=\"#444\"/>";
  s += "<g font-size=\"10\" fill=\"#222\">";
  for (double v : yt.values) {
    s += "<text x=\"" + num(f.left - 4) + "\" y=\"" + num(f.py(v) + 3.5) +
         "\" text-anchor=\"end\">" + xml_escape(tick_label(v, yt.step)) + "</text>";
  }
  for (double v : xt.values) {
    const double x = f.px(v), y = f.top + f.height;
    s += "<line x1=\"" + num(x) + "\" y1=\"" + num(y) + "\" x2=\"" + num(x) + "\" y2=\"" +
         num(y + 4) + "\" stroke=\"#444\"/>";
    s += "<text x=\"" + num(x) + "\" y=\"" + num(y + 14) + "\" text-anchor=\"middle\">" +
         xml_escape(tick_label(v, xt.step)) + "</text>";
  }
  s += "<text x=\"" + num(f.left + f.width / 2) + "\" y=\"" + num(f.top + f.height + 28) +
       "\" text-anchor=\"middle\" fill=\"#555\">" + xml_escape(x_label) + "</text></g>";
}

// Polylines of one line, split at non-finite values; a lone point is a dot.
void polyline(const Frame& f, const Line& l, const char* colour, std::string* svg) {
  const size_t n = l.x.size();
  const size_t stride = n > kMaxPoints ? (n + kMaxPoints - 1) / kMaxPoints : 1;
  std::vector<std::pair<double, double>> run;
  auto flush = [&] {
    if (run.size() == 1) {
      *svg += "<circle cx=\"" + num(run[0].first) + "\" cy=\"" + num(run[0].second) +
              "\" r=\"2.5\" fill=\"" + colour + "\"/>";
    } else if (run.size() > 1) {
      *svg += "<polyline fill=\"none\" stroke=\"" + std::string(colour) +
              "\" stroke-width=\"1.5\" points=\"";
      for (const auto& [x, y] : run) *svg += num(x) + "," + num(y) + " ";
      svg->back() = '"';
      *svg += "/>";
    }
    run.clear();
  };
  for (size_t i = 0; i < n; ++i) {
    if (i % stride != 0 && i + 1 != n) continue;
    if (!std::isfinite(l.y[i]) || !std::isfinite(l.x[i])) {
      flush();
      continue;
    }
    run.emplace_back(f.px(l.x[i]), f.py(l.y[i]));
  }
  flush();
}

void legend(const Chart& chart, double top, double width, std::string* svg) {
  const double column = (width - 16) / 2;
  for (size_t i = 0; i < chart.lines.size(); ++i) {
    const double x = 8 + static_cast<double>(i % 2) * column;
    const size_t row = i / 2;  // two entries a row
    const double y = top + static_cast<double>(row) * kLegendRow;
    *svg += "<rect x=\"" + num(x) + "\" y=\"" + num(y + 3) +
            "\" width=\"12\" height=\"4\" fill=\"" + kColours[i % 8] + "\"/><text x=\"" +
            num(x + 16) + "\" y=\"" + num(y + 9) + "\" font-size=\"10\" fill=\"#222\">" +
            xml_escape(chart.lines[i].label) + "</text>";
  }
}

}  // namespace

Ticks nice_ticks(double lo, double hi, int target) {
  Ticks t;
  // A range far below the values' own precision (0 and a subnormal, or two floats one ulp
  // apart) has no nice steps: its step would underflow and the loop below never end.
  const double scale = std::max({1.0, std::abs(lo), std::abs(hi)});
  if (!(hi > lo) || target < 2 || !std::isfinite(hi - lo) || hi - lo < 1e-12 * scale) {
    t.values = {lo};
    return t;
  }
  const double raw = (hi - lo) / (target - 1);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double best = power, best_error = std::numeric_limits<double>::infinity();
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    const double step = m * power;
    const double count = std::ceil(hi / step - 1e-9) - std::floor(lo / step + 1e-9) + 1;
    const double error = std::abs(count - target);
    if (error < best_error) {
      best = step;
      best_error = error;
    }
  }
  t.step = best;
  const double first = std::floor(lo / best + 1e-9), last = std::ceil(hi / best - 1e-9);
  if (!std::isfinite(first) || !std::isfinite(last) || last - first > 100) {
    t.values = {lo, hi};
    t.step = hi - lo;
    return t;
  }
  for (double k = first; k <= last + 0.5; k += 1) t.values.push_back(k * best);
  return t;
}

std::string tick_label(double value, double step) {
  static const struct {
    double scale;
    const char* suffix;
  } kUnits[] = {{1e9, "G"}, {1e6, "M"}, {1e3, "k"}, {1, ""}};
  const double mag = std::max(std::abs(value), std::abs(step));
  for (const auto& u : kUnits) {
    const double from = u.scale == 1e3 ? 1e4 : u.scale;  // 1000..9999 stay plain
    if (mag < from && u.scale > 1) continue;
    const double s = step / u.scale, v = value / u.scale;
    if (std::abs(v) < 1e-12 * s && u.scale > 1) return "0";
    const int decimals = s >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(s) - 1e-9));
    char buf[48];
    std::snprintf(buf, sizeof(buf), "%.*f%s", std::min(decimals, 9),
                  std::abs(v) < 1e-12 * s ? 0.0 : v, u.suffix);
    std::string out = buf;
    if (out.rfind("-0", 0) == 0 && std::strtod(buf, nullptr) == 0) out.erase(0, 1);
    return out;
  }
  return "";
}

std::string chart_svg(const Chart& chart, const ChartStyle& style) {
  Range xr, yr;
  for (const Line& l : chart.lines) {
    for (size_t i = 0; i < l.x.size(); ++i) {
      if (!std::isfinite(l.y[i])) continue;
      xr.add(l.x[i]);
      yr.add(l.y[i]);
    }
  }
  xr = widened(xr);
  yr = widened(yr);
  const Ticks xt = nice_ticks(xr.lo, xr.hi, 5), yt = nice_ticks(yr.lo, yr.hi, 5);
  const Frame f{kLeft,
                kTitle,
                style.width - kLeft - kRight,
                style.height - kTitle - kBottom,
                xt.values.front(),
                xt.values.back(),
                yt.values.front(),
                yt.values.back()};
  const size_t legend_rows = chart.lines.size() > 1 ? (chart.lines.size() + 1) / 2 : 0;
  const double height = style.height + static_cast<double>(legend_rows) * kLegendRow;
  std::string s = "<svg class=\"chart\" width=\"" + std::to_string(style.width) + "\" height=\"" +
                  num(height) + "\" viewBox=\"0 0 " + std::to_string(style.width) + " " +
                  num(height) + "\" font-family=\"sans-serif\" role=\"img\"><title>" +
                  xml_escape(chart.title) + "</title>";
  s += "<text x=\"8\" y=\"15\" font-size=\"12\" font-weight=\"bold\" fill=\"#111\">" +
       xml_escape(chart.title) + "</text>";
  axes(f, xt, yt, chart.x_label, &s);
  for (size_t i = 0; i < chart.lines.size(); ++i) polyline(f, chart.lines[i], kColours[i % 8], &s);
  if (legend_rows > 0) legend(chart, style.height - 2, style.width, &s);
  s += "</svg>";
  return s;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace cimarl::report
