#include "cli/report/html_page.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "cli/report/charts.h"
#include "cli/report/svg_chart.h"

namespace cimarl::report {
namespace {

const char* const kStyle =
    "body{font-family:sans-serif;margin:1.5em auto;max-width:1240px;color:#111;padding:0 1em}"
    "h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}"
    "table{border-collapse:collapse;margin:.5em 0 1em}"
    "td,th{border:1px solid #ccc;padding:.2em .6em;text-align:left;font-size:.9em}"
    "td.num{text-align:right;font-variant-numeric:tabular-nums}"
    "th{background:#f2f2f2}.charts{display:flex;flex-wrap:wrap;gap:10px}"
    "svg.chart{border:1px solid #ddd;background:#fff}"
    ".episodes{display:flex;flex-wrap:wrap;gap:10px}"
    ".episodes svg{border:1px solid #ddd;width:560px;height:auto}"
    "pre{background:#f7f7f7;border:1px solid #ddd;padding:.6em;overflow:auto;font-size:.85em}"
    ".note{color:#555}nav a{margin-right:1em}";

std::string esc(const std::string& s) { return xml_escape(s); }

std::string cell(const std::string& text, bool numeric = false) {
  return std::string(numeric ? "<td class=\"num\">" : "<td>") + esc(text) + "</td>";
}

std::string row(std::initializer_list<std::string> cells, size_t numeric_from = 1) {
  std::string r = "<tr>";
  size_t i = 0;
  for (const std::string& c : cells) r += cell(c, i++ >= numeric_from);
  return r + "</tr>\n";
}

std::string header(std::initializer_list<const char*> names) {
  std::string r = "<tr>";
  for (const char* n : names) r += "<th>" + std::string(n) + "</th>";
  return r + "</tr>\n";
}

std::string note(const std::string& text) { return "<p class=\"note\">" + esc(text) + "</p>\n"; }

// The value of a top-level `name: value` line of the config text, quotes removed.
std::string config_value(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + ":", 0) != 0) continue;
    std::string v = line.substr(name.size() + 1);
    const size_t b = v.find_first_not_of(" \"");
    const size_t e = v.find_last_not_of(" \"");
    return b == std::string::npos ? "" : v.substr(b, e - b + 1);
  }
  return "";
}

std::string summary(const RunData& run) {
  std::string s = "<h2 id=\"summary\">Summary</h2>\n<table>\n" + header({"file", "holds"});
  s += row({"config.pbtxt", run.config_path.empty() ? "absent" : "present"}, 9);
  if (run.metrics) {
    const MetricsTable& t = *run.metrics;
    std::string holds =
        std::to_string(t.rows.size()) + " rows, " + std::to_string(t.columns.size()) + " columns";
    if (!t.rows.empty()) {
      holds += "; last at episode " + format_number(t.rows.back()[0]);
      const int steps = t.column_of("env_steps");
      if (steps >= 0) holds += ", " + format_number(t.rows.back()[steps]) + " env steps";
    }
    s += row({"metrics.csv", holds}, 9);
  } else {
    s += row({"metrics.csv", "absent"}, 9);
  }
  for (const RoleScalars& r : run.tensorboard) {
    s += row({"tb/" + r.role + "/", std::to_string(r.files.size()) + " event files, " +
                                        std::to_string(r.series.size()) + " tags"},
             9);
  }
  if (run.tensorboard.empty()) s += row({"tb/", "absent"}, 9);
  s += row({"status.jsonl", run.status ? std::to_string(run.status->rows.size()) + " lines"
                                       : "absent (written by cimarl launch)"},
           9);
  s += row({"checkpoints/", run.checkpoints.empty() ? "none"
                                                    : std::to_string(run.checkpoints.size()) +
                                                          ", latest " + run.checkpoints.back()},
           9);
  for (const EvalFile& e : run.evals) s += row({e.path, "evaluation JSON"}, 9);
  return s + "</table>\n";
}

std::string final_numbers(const RunData& run) {
  std::string s = "<h2 id=\"final\">Final numbers</h2>\n";
  if (!run.metrics || run.metrics->rows.empty()) return s + note("metrics.csv has no rows.");
  const MetricsTable& t = *run.metrics;
  s += note(
      "The last row of metrics.csv, as written (means over the episodes of its logging "
      "period; the algorithm's metrics at that time).");
  s += "<table>\n" + header({"column", "value"});
  for (size_t c = 0; c < t.columns.size(); ++c) s += row({t.columns[c], t.last_row_text[c]});
  return s + "</table>\n";
}

// One table per evaluation schedule of metrics.csv (eval/*, eval2/*): its last result.
std::string periodic_eval(const MetricsTable& t) {
  if (t.rows.empty()) return "";
  std::string s;
  for (const std::string& prefix : {std::string("eval/"), std::string("eval2/")}) {
    const int at = t.column_of(prefix + "episode");
    if (at < 0) continue;
    if (t.rows.back()[at] == 0) {
      s += note("No periodic evaluation yet (" + prefix + "episode is 0).");
      continue;
    }
    s += "<h3>Last periodic evaluation " + esc(prefix) + "* (metrics.csv, training episode " +
         esc(t.last_row_text[at]) + ")</h3>\n<table>\n" + header({"metric", "mean"});
    for (size_t c = 0; c < t.columns.size(); ++c) {
      if (t.columns[c].rfind(prefix, 0) == 0 && static_cast<int>(c) != at) {
        s += row({t.columns[c].substr(prefix.size()), t.last_row_text[c]});
      }
    }
    s += "</table>\n";
  }
  return s;
}

std::string eval_file(const EvalFile& e) {
  std::string s = "<h3>" + esc(e.path) + "</h3>\n<table>\n" + header({"key", "value"});
  for (const auto& [k, v] : e.fields) s += row({k, v});
  return s + "</table>\n";
}

std::string own_evaluation(const RunData& run, const RunEvaluation& ev) {
  std::string s;
  if (ev.evaluated) {
    const EvalResult& r = ev.result;
    s += "<h3>Evaluation by this report</h3>\n" +
         note(std::to_string(r.episodes) + " test episodes of " + r.scenario + " (" + r.algorithm +
              "), seed " + std::to_string(ev.seed) + ", no exploration, checkpoint " +
              ev.checkpoint + " (" + std::to_string(ev.trained_episodes) +
              " training episodes): the numbers of `cimarl eval " + run.dir + " --episodes " +
              std::to_string(r.episodes) + " --seed " + std::to_string(ev.seed) + "`.");
    s += "<table id=\"evaluation\">\n" + header({"metric", "mean", "std"});
    for (const MetricStat& m : r.metrics) {
      s += row({m.name, format_number(m.mean), format_number(m.std)});
    }
    s += row({"return", format_number(r.return_mean), ""});
    s += "</table>\n";
  }
  if (!ev.episode_svgs.empty()) {
    s += "<h3>Test episodes drawn (as cimarl render draws them, seed " + std::to_string(ev.seed) +
         ")</h3>\n<div class=\"episodes\">\n";
    for (const std::string& svg : ev.episode_svgs) s += svg + "\n";
    s += "</div>\n";
  }
  return s;
}

std::string evaluation(const RunData& run, const PageOptions& o) {
  std::string s = "<h2 id=\"eval\">Evaluation</h2>\n";
  if (run.metrics) s += periodic_eval(*run.metrics);
  for (const EvalFile& e : run.evals) s += eval_file(e);
  if (o.evaluation != nullptr) {
    s += own_evaluation(run, *o.evaluation);
  } else if (!o.evaluation_note.empty()) {
    s += note(o.evaluation_note);
  }
  return s;
}

std::string chart_grid(const std::vector<Chart>& charts) {
  std::string s = "<div class=\"charts\">\n";
  for (const Chart& c : charts) s += chart_svg(c) + "\n";
  return s + "</div>\n";
}

std::string curves(const RunData& run) {
  std::string s = "<h2 id=\"curves\">Learning curves</h2>\n";
  const std::vector<ChartGroup> groups = learning_curves(run);
  if (groups.empty()) return s + note("No scalars: no metrics.csv rows and no tb/ event files.");
  s += note(
      "x: env steps (a worker's line: that worker's steps). Sources: metrics.csv and "
      "tb/<role>/ event files; a TensorBoard line equal to the CSV's is not repeated.");
  for (const ChartGroup& g : groups) {
    s += "<h3>" + esc(g.name) + "/</h3>\n" + chart_grid(g.charts);
  }
  return s;
}

struct Stats {
  double last = NAN, min = NAN, mean = NAN, max = NAN;
};

Stats stats_of(const std::vector<double>& v) {
  Stats st;
  double sum = 0;
  int n = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    st.last = x;
    st.min = n == 0 ? x : std::min(st.min, x);
    st.max = n == 0 ? x : std::max(st.max, x);
    sum += x;
    ++n;
  }
  if (n > 0) st.mean = sum / n;
  return st;
}

std::string stats_row(const std::string& name, const Stats& st) {
  return row({name, format_number(st.last), format_number(st.min), format_number(st.mean),
              format_number(st.max)});
}

std::string system_counters(const RunData& run) {
  std::string s = "<h2 id=\"system\">System counters</h2>\n";
  if (!run.status) {
    return s + note(
                   "No status.jsonl: it is written by `cimarl launch` (one line a second). For "
                   "a `cimarl train` run the system/ curves above come from tb/train/.");
  }
  const StatusLog& log = *run.status;
  if (log.rows.empty()) return s + note(log.path + " has no lines.");
  s += note(log.path + ": " + std::to_string(log.rows.size()) +
            " lines (one a second). Rates derived between consecutive lines; policy_lag.* are "
            "the learner's percentiles of the batches' policy lag (in weight versions).");
  s += "<table id=\"status\">\n" + header({"field", "last", "min", "mean", "max"});
  for (const char* counter : {"env_steps", "updates"}) {
    if (log.field_of(counter) >= 0) {
      s += stats_row(std::string(counter) + " per s (derived)",
                     stats_of(derived_rate(log, counter)));
    }
  }
  std::vector<size_t> fields = status_field_order(log);
  if (log.field_of("time_s") >= 0) fields.insert(fields.begin(), log.field_of("time_s"));
  for (size_t f : fields) {
    std::vector<double> v;
    for (const auto& r : log.rows) v.push_back(r[f]);
    s += stats_row(log.fields[f], stats_of(v));
  }
  s += "</table>\n";
  return s + chart_grid(status_charts(log));
}

std::string config_section(const RunData& run) {
  std::string s = "<h2 id=\"config\">Config</h2>\n";
  if (run.config_path.empty()) return s + note("No config.pbtxt in the run directory.");
  return s + note(run.config_path) + "<pre>" + esc(run.config_text) + "</pre>\n";
}

std::string notes_section(const RunData& run) {
  if (run.notes.empty()) return "";
  std::string s = "<h2 id=\"notes\">Notes</h2>\n<ul>\n";
  for (const std::string& n : run.notes) s += "<li>" + esc(n) + "</li>\n";
  return s + "</ul>\n";
}

}  // namespace

std::string format_number(double v) {
  if (std::isnan(v)) return "-";
  char buf[40];
  if (std::abs(v) < 1e15 && v == std::floor(v)) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.6g", v);
  }
  return buf;
}

std::string report_html(const RunData& run, const PageOptions& options) {
  const std::string scenario = config_value(run.config_text, "scenario");
  const std::string algorithm = config_value(run.config_text, "algorithm");
  const std::string seed = config_value(run.config_text, "seed");
  std::string title = "cimarl report: " + run.dir;
  std::string s = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                  esc(title) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n";
  s += "<h1>" + esc(title) + "</h1>\n";
  if (!scenario.empty() || !algorithm.empty()) {
    s += "<p>" + esc(algorithm) + " on " + esc(scenario) +
         (seed.empty() ? "" : ", seed " + esc(seed)) + "</p>\n";
  }
  s += "<nav><a href=\"#summary\">summary</a><a href=\"#final\">final numbers</a><a "
       "href=\"#eval\">evaluation</a><a href=\"#curves\">learning curves</a><a "
       "href=\"#system\">system counters</a><a href=\"#config\">config</a></nav>\n";
  s += summary(run) + final_numbers(run) + evaluation(run, options) + curves(run) +
       system_counters(run) + config_section(run) + notes_section(run);
  return s + "</body>\n</html>\n";
}

}  // namespace cimarl::report
