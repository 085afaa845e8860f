#include "cli/experiment/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "cli/experiment/learning_speed.h"
#include "cli/experiment/run_files.h"
#include "cli/experiment/stats.h"
#include "common/files.h"
#include "common/machine.h"
#include "common/process.h"

namespace cimarl::experiment {
namespace {

constexpr size_t kMaxCurvePoints = 500;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string num(double v, int digits = 3) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string sig(double v) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string commit_text() {
  const CommandOutput head = run_command("git", {"rev-parse", "--short", "HEAD"});
  if (head.exit_code != 0) return "unknown (not a git checkout)";
  const CommandOutput dirty = run_command("git", {"status", "--porcelain", "--untracked-files=no"});
  return "`" + trimmed(head.output) + "`" +
         (dirty.exit_code == 0 && !trimmed(dirty.output).empty() ? " (with uncommitted changes)"
                                                                 : "");
}

std::string utc_now() {
  char buf[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return buf;
}

// Metrics where smaller is better: the paper's differences are (c - x) / c for them.
bool lower_is_better(const std::string& metric) {
  return metric == "distance" || metric == "collision_rate" || metric == "steps_to_goal";
}

// The column names of a task whose runs have no evaluation yet (afterwards the evaluation
// JSON's own names are used).
std::vector<std::string> default_metrics(const std::string& scenario) {
  if (scenario.rfind("turtlebot3", 0) == 0) {
    return {"success_rate", "collision_rate", "steps_to_goal"};
  }
  return {"coverage", "distance"};
}

// The evaluations of a task: the plan's (extra -1), then the task's extra ones.
struct EvalColumn {
  int extra = -1;
  std::string label;  // Task.eval_label for the plan's
};

std::vector<EvalColumn> evals_of(const Task& t) {
  std::vector<EvalColumn> out = {{-1, t.eval_label()}};
  for (int k = 0; k < t.extra_eval_size(); ++k) out.push_back({k, t.extra_eval(k).label()});
  return out;
}

// The finished runs of one entry on one task.
struct EntryResults {
  int entry = 0;
  std::vector<const RunSpec*> runs;  // all seeds
  std::vector<const RunSpec*> done;  // with the plan's evaluation
  // by_eval[e][metric]: the per-seed means of the runs with evaluation e (evals_of order).
  std::vector<std::map<std::string, std::vector<double>>> by_eval;

  const std::vector<double>& values(size_t e, const std::string& metric) const {
    static const std::vector<double> kNone;
    if (e >= by_eval.size()) return kNone;
    const auto it = by_eval[e].find(metric);
    return it == by_eval[e].end() ? kNone : it->second;
  }
};

struct TaskResults {
  std::vector<EntryResults> entries;
  std::vector<std::string> metrics;  // the scenario's, as its evaluation JSON orders them
};

std::optional<EvalResult> read_eval_or_warn(const RunSpec& r, int extra) {
  try {
    return read_eval(r, extra);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "[experiment] %s: %s (counted as missing)\n", r.name().c_str(), ex.what());
  }
  return std::nullopt;
}

TaskResults gather(const LoadedPlan& lp, int task) {
  TaskResults tr;
  const std::vector<EvalColumn> evals = evals_of(lp.plan.task(task));
  std::map<int, size_t> index;
  for (const auto& r : lp.runs) {
    if (r.task != task) continue;
    if (index.count(r.entry) == 0) {
      index[r.entry] = tr.entries.size();
      tr.entries.emplace_back();
      tr.entries.back().entry = r.entry;
      tr.entries.back().by_eval.resize(evals.size());
    }
    EntryResults& e = tr.entries[index[r.entry]];
    e.runs.push_back(&r);
    for (size_t k = 0; k < evals.size(); ++k) {
      const std::optional<EvalResult> ev = read_eval_or_warn(r, evals[k].extra);
      if (!ev) continue;
      if (k == 0) e.done.push_back(&r);
      for (const EvalMetric& m : ev->metrics) {
        e.by_eval[k][m.name].push_back(m.mean);
        if (std::find(tr.metrics.begin(), tr.metrics.end(), m.name) == tr.metrics.end()) {
          tr.metrics.push_back(m.name);
        }
      }
    }
  }
  if (tr.metrics.empty()) tr.metrics = default_metrics(lp.plan.task(task).scenario());
  return tr;
}

std::string seeds_text(const EntryResults& e) {
  if (e.done.size() == e.runs.size()) return std::to_string(e.runs.size());
  return "n = " + std::to_string(e.done.size()) + " of " + std::to_string(e.runs.size()) + " seeds";
}

std::string mean_std_text(const std::vector<double>& x, int digits = 3) {
  if (x.empty()) return "not run";
  if (x.size() == 1) return num(x[0], digits) + " ± n/a";
  return num(mean(x), digits) + " ± " + num(sample_std(x), digits);
}

const PaperFigure* paper_of(const Task& t, const std::string& label) {
  for (const auto& p : t.paper()) {
    if (p.label() == label) return &p;
  }
  return nullptr;
}

// The paper's figures exist for its particle metrics only.
bool paper_has(const std::string& metric) { return metric == "coverage" || metric == "distance"; }
double paper_value(const PaperFigure& p, const std::string& metric) {
  return metric == "coverage" ? p.coverage() : p.distance();
}

// The paper's differences: (x - c) / c, or (c - x) / c where smaller is better, so that
// negative is worse.
std::string difference_text(const std::string& metric, double x, double ref) {
  return lower_is_better(metric) ? percent_text(ref - x, ref) : percent_text(x - ref, ref);
}

std::string heading(const std::string& metric, const EvalColumn& ev, bool several) {
  return several && !ev.label.empty() ? metric + " (" + ev.label + ")" : metric;
}

std::string welch_cells(const std::vector<double>& ours, const std::vector<double>& theirs) {
  const WelchResult w = welch_t_test(ours, theirs);
  if (!w.valid) return " n/a | | |";
  return " " + num(w.t, 2) + " | " + num(w.df, 1) + " | " + sig(w.p) + " |";
}

void comparison_tables(std::ostringstream& md, const LoadedPlan& lp, int task,
                       const TaskResults& tr, Entry::Group group, const EntryResults& ref) {
  const Plan& plan = lp.plan;
  const Task& t = plan.task(task);
  const std::vector<EvalColumn> evals = evals_of(t);
  const bool several = evals.size() > 1;
  const std::string& ref_label = plan.entry(ref.entry).label();
  const PaperFigure* ref_paper = paper_of(t, ref_label);
  std::vector<const EntryResults*> rows;
  if (group == Entry::ABLATION) rows.push_back(&ref);
  for (const auto& e : tr.entries) {
    if (plan.entry(e.entry).group() == group) rows.push_back(&e);
  }
  // The paper's columns only where the plan gives the paper's figures for these entries.
  bool show_paper = false;
  for (const EntryResults* e : rows) {
    show_paper |= e->entry != ref.entry && paper_of(t, plan.entry(e->entry).label()) != nullptr;
  }
  auto paper_column = [&](size_t ev, const std::string& m) {
    return show_paper && ev == 0 && paper_has(m);
  };
  md << "| entry | seeds |";
  std::string rule = "|---|---|";
  for (size_t ev = 0; ev < evals.size(); ++ev) {
    for (const auto& m : tr.metrics) {
      md << " " << heading(m, evals[ev], several) << " | vs " << ref_label << " |";
      rule += "---:|---:|";
      if (paper_column(ev, m)) {
        md << " paper | paper vs " << ref_label << " |";
        rule += "---:|---:|";
      }
    }
  }
  md << "\n" << rule << "\n";
  for (const EntryResults* e : rows) {
    const Entry& en = plan.entry(e->entry);
    const bool is_ref = e->entry == ref.entry;
    const PaperFigure* p = paper_of(t, en.label());
    md << "| " << en.label() << (is_ref ? " (reference)" : "") << " | " << seeds_text(*e) << " |";
    for (size_t ev = 0; ev < evals.size(); ++ev) {
      for (const auto& m : tr.metrics) {
        const std::vector<double>& x = e->values(ev, m);
        const std::vector<double>& rx = ref.values(ev, m);
        const std::string vs = is_ref                    ? "—"
                               : x.empty() || rx.empty() ? "n/a"
                                                         : difference_text(m, mean(x), mean(rx));
        md << " " << mean_std_text(x) << " | " << vs << " |";
        if (!paper_column(ev, m)) continue;
        std::string value, diff;
        if (p != nullptr) {
          value = num(paper_value(*p, m), 2);
          if (is_ref) {
            diff = "—";
          } else if (ref_paper != nullptr) {
            diff = difference_text(m, paper_value(*p, m), paper_value(*ref_paper, m));
          }
        }
        md << " " << value << " | " << diff << " |";
      }
    }
    md << "\n";
  }
  for (size_t ev = 0; ev < evals.size(); ++ev) {
    md << "\nWelch's t-test of " << ref_label << " against each entry on the per-seed means"
       << (several && !evals[ev].label.empty() ? " of the " + evals[ev].label + " evaluation" : "")
       << " (t > 0: " << ref_label << " larger; df by Welch-Satterthwaite; p two-sided):\n\n"
       << "| " << ref_label << " vs |";
    std::string welch_rule = "|---|";
    for (const auto& m : tr.metrics) {
      md << " " << heading(m, evals[ev], several) << " t | df | p |";
      welch_rule += "---:|---:|---:|";
    }
    md << "\n" << welch_rule << "\n";
    for (const EntryResults* e : rows) {
      if (e->entry == ref.entry) continue;
      md << "| " << plan.entry(e->entry).label() << " |";
      for (const auto& m : tr.metrics) md << welch_cells(ref.values(ev, m), e->values(ev, m));
      md << "\n";
    }
  }
  bool any_missing = false;
  for (const EntryResults* e : rows) any_missing |= e->done.size() < 2;
  if (any_missing) md << "\n(n/a: a t-test needs at least 2 finished seeds on each side.)\n";
  md << "\n";
}

// The per-run numbers of Task.speed_metric for the finished runs of an entry.
struct EntrySpeed {
  std::vector<LearningSpeed> runs;  // of `done`, in order; has_curve false where none
  std::vector<double> episodes, auc;
  int reached = 0;
};

EntrySpeed entry_speed(const EntryResults& e, const Task& t) {
  EntrySpeed s;
  for (const RunSpec* r : e.done) {
    const LearningSpeed ls = learning_speed(read_curve(r->dir, t.speed_metric()), t.speed_level());
    s.runs.push_back(ls);
    if (!ls.has_curve) continue;
    s.episodes.push_back(static_cast<double>(ls.episodes_to_level));
    s.auc.push_back(ls.normalised_auc);
    s.reached += ls.reached;
  }
  return s;
}

void speed_tables(std::ostringstream& md, const LoadedPlan& lp, int task, const TaskResults& tr,
                  const EntryResults& ref) {
  const Plan& plan = lp.plan;
  const Task& t = plan.task(task);
  const std::string& ref_label = plan.entry(ref.entry).label();
  const std::string level = sig(t.speed_level());
  const std::string metric = "`" + t.speed_metric() + "`";
  md << "### " << t.scenario() << ": learning speed\n\n"
     << "Per finished run, from the metrics.csv column " << metric
     << (t.speed_metric().find('/') != std::string::npos
             ? " (read at the episodes of its evaluations)"
             : " (every logged row)")
     << ": the first training episode at which it is >= " << level
     << ", and the area under its curve divided by the curve's episode span (its mean level). "
     << "A run that never reaches " << level << " is counted as not reached; in the mean, the "
     << "std and the t-test its value is the episode of its curve's last point, a censored "
     << "value (the true one is later, if any), marked >= in the per-seed table.\n\n"
     << "| entry | seeds | reached " << level << " | episodes to " << level
     << " | area / span |\n|---|---|---:|---:|---:|\n";
  std::map<int, EntrySpeed> speeds;
  for (const auto& e : tr.entries) speeds[e.entry] = entry_speed(e, t);
  for (const auto& e : tr.entries) {
    const EntrySpeed& s = speeds[e.entry];
    md << "| " << plan.entry(e.entry).label() << (e.entry == ref.entry ? " (reference)" : "")
       << " | " << seeds_text(e) << " | " << s.reached << " of " << s.episodes.size() << " | "
       << mean_std_text(s.episodes, 0) << " | " << mean_std_text(s.auc) << " |\n";
  }
  md << "\nWelch's t-test of " << ref_label
     << " against each entry (t < 0 in episodes: " << ref_label << " reaches " << level
     << " sooner):\n\n| " << ref_label
     << " vs | episodes t | df | p | area t | df | p |\n|---|---:|---:|---:|---:|---:|---:|\n";
  const EntrySpeed& rs = speeds[ref.entry];
  for (const auto& e : tr.entries) {
    if (e.entry == ref.entry) continue;
    const EntrySpeed& s = speeds[e.entry];
    md << "| " << plan.entry(e.entry).label() << " |" << welch_cells(rs.episodes, s.episodes)
       << welch_cells(rs.auc, s.auc) << "\n";
  }
  md << "\nPer seed: episodes to " << level << " / area over span.\n\n";
  std::set<int64_t> seeds;
  for (const auto& e : tr.entries) {
    for (const RunSpec* r : e.runs) seeds.insert(r->seed);
  }
  md << "| entry |";
  for (int64_t sd : seeds) md << " seed " << sd << " |";
  md << "\n|---|";
  for (size_t i = 0; i < seeds.size(); ++i) md << "---:|";
  md << "\n";
  for (const auto& e : tr.entries) {
    const EntrySpeed& s = speeds[e.entry];
    md << "| " << plan.entry(e.entry).label() << " |";
    for (int64_t sd : seeds) {
      std::string cell;
      for (size_t i = 0; i < e.done.size(); ++i) {
        if (e.done[i]->seed != sd) continue;
        const LearningSpeed& ls = s.runs[i];
        cell = !ls.has_curve ? "no curve"
                             : (ls.reached ? "" : ">= ") + std::to_string(ls.episodes_to_level) +
                                   " / " + num(ls.normalised_auc);
      }
      md << " " << cell << " |";
    }
    md << "\n";
  }
  md << "\n";
}

struct Curve {
  std::string label;
  std::vector<int64_t> episode;
  std::vector<double> mean, std;
  std::vector<int> n;
};

Curve mean_curve(const std::string& label, const std::vector<const RunSpec*>& runs,
                 const std::string& column) {
  std::map<int64_t, std::vector<double>> at;
  for (const RunSpec* r : runs) {
    for (const CurvePoint& p :
         on_logging_grid(read_curve(r->dir, column), logging_period(r->dir, column))) {
      at[p.episode].push_back(p.value);
    }
  }
  Curve c;
  c.label = label;
  const size_t k = at.size();
  const size_t stride = k > kMaxCurvePoints ? (k + kMaxCurvePoints - 1) / kMaxCurvePoints : 1;
  size_t i = 0;
  for (const auto& [ep, values] : at) {
    if (i % stride == 0 || i + 1 == k) {
      c.episode.push_back(ep);
      c.mean.push_back(mean(values));
      c.std.push_back(sample_std(values));
      c.n.push_back(static_cast<int>(values.size()));
    }
    ++i;
  }
  return c;
}

std::string gp_quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// "eval2/success_rate" -> "eval2_success_rate": a curve's column in a file name.
std::string column_slug(const std::string& column) { return label_slug(column); }

std::string y_label(const std::string& column) {
  if (column == "return") return "episode return (mean of the last logged episodes)";
  if (column.find('/') != std::string::npos) return column + " (periodic evaluation)";
  return column + " (mean of the last logged training episodes)";
}

// Writes <figures>/<stem>.dat and .gp and runs gnuplot for .png and .svg. Returns the
// Markdown that shows the figure, or says why there is none.
std::string make_figure(const std::string& figures_dir, const std::string& stem,
                        const std::string& title, const std::string& column,
                        const std::vector<Curve>& curves, ResultsReport& report) {
  std::vector<const Curve*> drawn;
  for (const auto& c : curves) {
    if (!c.episode.empty()) drawn.push_back(&c);
  }
  if (drawn.empty()) {
    return "(no `" + column + "` curve yet: no finished run with it in its metrics.csv)\n\n";
  }
  std::ostringstream dat;
  dat << "# " << title << "\n# per entry: episode, mean of " << column
      << " over seeds, std, seeds\n";
  for (const auto& curve : drawn) {
    dat << "# " << curve->label << "\n";
    for (size_t j = 0; j < curve->episode.size(); ++j) {
      dat << curve->episode[j] << " " << curve->mean[j] << " " << curve->std[j] << " "
          << curve->n[j] << "\n";
    }
    dat << "\n\n";
  }
  std::ostringstream gp;
  gp << "# " << title << " (written by cimarl experiment; run in this directory)\n"
     << "set title " << gp_quoted(title) << " noenhanced\n"
     << "set xlabel 'training episodes'\nset ylabel " << gp_quoted(y_label(column))
     << " noenhanced\n"
     << "set key bottom right noenhanced\nset grid\nset format x '%.0s%c'\n";
  std::ostringstream plot;
  plot << "plot ";
  for (size_t i = 0; i < drawn.size(); ++i) {
    const std::string colour = kColours[i % (sizeof kColours / sizeof kColours[0])];
    if (i) plot << ", \\\n     ";
    plot << gp_quoted(stem + ".dat") << " index " << i
         << " using 1:($2-$3):($2+$3) with filledcurves fc rgb '" << colour
         << "' fs transparent solid 0.2 noborder notitle, \\\n     '' index " << i
         << " using 1:2 with lines lc rgb '" << colour << "' lw 2 title "
         << gp_quoted(drawn[i]->label);
  }
  gp << "set terminal pngcairo size 960,600 font 'Sans,11'\nset output " << gp_quoted(stem + ".png")
     << "\n"
     << plot.str() << "\nset output\n"
     << "set terminal svg size 960,600 dynamic font 'Sans,11'\nset output "
     << gp_quoted(stem + ".svg") << "\nreplot\nset output\n";
  write_file_atomic(figures_dir + "/" + stem + ".dat", dat.str());
  write_file_atomic(figures_dir + "/" + stem + ".gp", gp.str());
  std::string caption = "![" + title + "](figures/" + stem + ".png)\n\n[SVG](figures/" + stem +
                        ".svg), data `figures/" + stem + ".dat`, script `figures/" + stem +
                        ".gp`. Line: mean over finished seeds; band: ± one " +
                        "standard deviation.\n\n";
  if (!report.figures_ok && report.figures_problem.find("not installed") != std::string::npos) {
    return "**No figure: " + report.figures_problem + ".** Data `figures/" + stem +
           ".dat`, script `figures/" + stem + ".gp` (`cd figures && gnuplot " + stem + ".gp`).\n\n";
  }
  const CommandOutput r = run_command("gnuplot", {stem + ".gp"}, figures_dir);
  if (r.exit_code == 127) {
    report.figures_ok = false;
    report.figures_problem = "gnuplot is not installed";
    return "**No figure: gnuplot is not installed.** Data `figures/" + stem +
           ".dat`, script `figures/" + stem + ".gp` (`cd figures && gnuplot " + stem + ".gp`).\n\n";
  }
  if (r.exit_code != 0) {
    report.figures_ok = false;
    report.figures_problem = "gnuplot failed on " + stem + ".gp: " + trimmed(r.output);
    return "**No figure: gnuplot failed on `figures/" + stem + ".gp`:** `" + trimmed(r.output) +
           "`\n\n";
  }
  return caption;
}

// "0.850 / 0.120": the means of an evaluation's metrics, in `metrics` order.
std::string eval_cell(const EvalResult& ev, const std::vector<std::string>& metrics) {
  std::string out;
  for (const auto& m : metrics) {
    const EvalMetric* x = ev.metric(m);
    out += (out.empty() ? "" : " / ") + (x ? num(x->mean) : std::string("n/a"));
  }
  return out;
}

std::string run_cell(const RunSpec& r, const Task& t, const std::vector<std::string>& metrics) {
  const WallTime w = read_wall(r);
  const std::string wall = duration_text(w.train_s + w.eval_s);
  std::optional<EvalResult> ev;
  try {
    ev = read_eval(r);
  } catch (const std::exception&) {
    return "bad eval JSON";
  }
  if (ev) {
    // A run finished under another episode budget is kept (never redone), and said so.
    const int64_t trained = latest_checkpoint_episodes(r.dir);
    const std::string budget =
        trained >= 0 && trained != r.episodes ? ", trained " + std::to_string(trained) : "";
    std::string cell = eval_cell(*ev, metrics);
    for (const EvalColumn& x : evals_of(t)) {
      if (x.extra < 0) continue;
      std::optional<EvalResult> xe;
      try {
        xe = read_eval(r, x.extra);
      } catch (const std::exception&) {
      }
      cell += "; " + x.label + " " + (xe ? eval_cell(*xe, metrics) : std::string("not run"));
    }
    return cell + " (" + wall + budget + ")";
  }
  switch (run_status(r)) {
    case RunStatus::kEvaluate:
      return "trained, not evaluated";
    case RunStatus::kResume:
      return "at " + std::to_string(last_logged_episode(r.dir)) + " of " +
             std::to_string(r.episodes) + " episodes";
    default:
      return std::filesystem::exists(r.dir) ? "started, no checkpoint" : "not started";
  }
}

void per_seed_table(std::ostringstream& md, const Plan& plan, int task, const TaskResults& tr) {
  std::set<int64_t> seeds;
  for (const auto& e : tr.entries) {
    for (const RunSpec* r : e.runs) seeds.insert(r->seed);
  }
  std::string names;
  for (const auto& m : tr.metrics) names += (names.empty() ? "" : " / ") + m;
  md << names << " of each run's evaluation";
  if (plan.task(task).extra_eval_size() > 0) md << ", then of each extra evaluation";
  md << " (wall time of training and evaluation).\n\n| entry |";
  for (int64_t s : seeds) md << " seed " << s << " |";
  md << "\n|---|";
  for (size_t i = 0; i < seeds.size(); ++i) md << "---:|";
  md << "\n";
  for (const auto& e : tr.entries) {
    md << "| " << plan.entry(e.entry).label() << " |";
    for (int64_t s : seeds) {
      const RunSpec* run = nullptr;
      for (const RunSpec* r : e.runs) {
        if (r->seed == s) run = r;
      }
      md << " " << (run ? run_cell(*run, plan.task(task), tr.metrics) : "") << " |";
    }
    md << "\n";
  }
  md << "\n";
}

// Which binaries trained the finished runs (<run>/trained_by.jsonl), e.g. "`v1-3-gabc`
// (commit abc...) for 12 runs; not recorded for 2 runs".
std::string trained_by_text(const LoadedPlan& lp) {
  std::map<std::string, int> by_build;
  int unrecorded = 0, finished = 0;
  for (const auto& r : lp.runs) {
    if (!std::filesystem::exists(r.eval_path())) continue;
    ++finished;
    const std::vector<BuildRecord> records = read_trained_by(r.dir);
    if (records.empty()) ++unrecorded;
    std::set<std::string> builds;
    for (const auto& b : records) {
      builds.insert("`" + b.describe + "` (commit `" + b.commit.substr(0, 12) + "`)");
    }
    for (const auto& b : builds) ++by_build[b];
  }
  if (finished == 0) return "no finished run yet";
  std::string out;
  for (const auto& [build, n] : by_build) {
    out += (out.empty() ? "" : "; ") + build + " for " + std::to_string(n) + " of " +
           std::to_string(finished) + " finished runs";
  }
  if (unrecorded > 0) {
    out += (out.empty() ? "" : "; ") + std::string("not recorded for ") +
           std::to_string(unrecorded) + " (trained before runs recorded it in trained_by.jsonl)";
  }
  return out;
}

// The text of a Markdown page's first heading ("# Title" -> "Title"), or `fallback`.
std::string first_heading(const std::string& text, const std::string& fallback) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] != '#') continue;
    const size_t start = line.find_first_not_of("# ");
    if (start != std::string::npos) return trimmed(line.substr(start));
  }
  return fallback;
}

}  // namespace

std::string percent_text(double difference, double ref) {
  if (ref == 0) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.2f%%", 100 * difference / ref);
  return buf;
}

std::string figure_stem(const std::string& plan, const std::string& scenario,
                        const std::string& column) {
  return plan + "_" + scenario + "_" + column_slug(column);
}

ResultsReport write_results(const LoadedPlan& lp) {
  ResultsReport report;
  const Plan& plan = lp.plan;
  std::filesystem::path results_dir = std::filesystem::path(lp.results).parent_path();
  if (results_dir.empty()) results_dir = ".";
  const std::string figures_dir = (results_dir / "figures").string();
  make_dirs(figures_dir);
  const std::string exe = self_exe();
  int ref_index = 0;
  for (int i = 0; i < plan.entry_size(); ++i) {
    if (plan.entry(i).reference()) ref_index = i;
  }
  report.runs_total = static_cast<int>(lp.runs.size());
  for (const auto& r : lp.runs) report.runs_done += run_status(r) == RunStatus::kDone;

  std::ostringstream md;
  md << "# Experiment `" << plan.name() << "`\n\n";
  if (!plan.notes().empty()) md << trimmed(plan.notes()) << "\n\n";
  md << "Written by `cimarl experiment " << lp.path << "` on " << utc_now() << ": "
     << report.runs_done << " of " << report.runs_total << " runs finished"
     << (report.runs_done < report.runs_total ? " (partial results)" : "")
     << ". Page written from commit " << commit_text() << "; runs trained by "
     << trained_by_text(lp) << ". Machine " << cpu_model() << ", " << cpu_count()
     << " cores; runs in `" << lp.out << "`, " << lp.jobs
     << " at a time, one update thread each.\n\n"
     << "Each run trains with `cimarl train` for the task's episodes, then `cimarl eval` runs "
     << plan.eval_episodes() << " greedy test episodes (seed " << plan.eval_seed()
     << "). Tables: mean ± standard deviation over seeds of the per-seed means (n - 1). "
     << "Differences relative to " << plan.entry(ref_index).label()
     << " as in the paper: (x - c) / c, or (c - x) / c where smaller is better (distance, "
        "collision_rate, steps_to_goal), so negative is worse.\n\n";

  for (int ti = 0; ti < plan.task_size(); ++ti) {
    const Task& t = plan.task(ti);
    const TaskResults tr = gather(lp, ti);
    const EntryResults* ref = nullptr;
    bool has_ablation = false;
    for (const auto& e : tr.entries) {
      if (e.entry == ref_index) ref = &e;
      has_ablation |= plan.entry(e.entry).group() == Entry::ABLATION;
    }
    md << "## " << t.scenario() << (t.title().empty() ? "" : " (" + t.title() + ")") << "\n\n"
       << t.episodes() << " training episodes per run.";
    for (const ExtraEval& x : t.extra_eval()) {
      std::string sets;
      for (const auto& st : x.set()) sets += (sets.empty() ? "`--set " : " `--set ") + st + "`";
      md << " Columns \"(" << x.label() << ")\": the same test episodes evaluated with " << sets
         << (t.eval_label().empty() ? "" : "; \"(" + t.eval_label() + ")\": as trained") << ".";
    }
    md << "\n\n";
    comparison_tables(md, lp, ti, tr, Entry::MAIN, *ref);
    std::vector<std::string> curves(t.curve().begin(), t.curve().end());
    if (curves.empty()) curves.emplace_back("return");
    for (const auto& column : curves) {
      std::vector<Curve> main_curves;
      for (const auto& e : tr.entries) {
        if (plan.entry(e.entry).group() == Entry::MAIN) {
          main_curves.push_back(mean_curve(plan.entry(e.entry).label(), e.done, column));
        }
      }
      md << make_figure(figures_dir, figure_stem(plan.name(), t.scenario(), column),
                        t.scenario() + ": " + (column == "return" ? "training return" : column) +
                            ", mean ± 1 std over seeds",
                        column, main_curves, report);
    }
    if (!t.speed_metric().empty()) speed_tables(md, lp, ti, tr, *ref);
    if (has_ablation) {
      md << "### " << t.scenario() << ": ablations\n\n";
      comparison_tables(md, lp, ti, tr, Entry::ABLATION, *ref);
      for (const auto& column : curves) {
        std::vector<Curve> ablation_curves;
        for (const auto& e : tr.entries) {
          if (plan.entry(e.entry).group() == Entry::ABLATION || e.entry == ref_index) {
            ablation_curves.push_back(mean_curve(plan.entry(e.entry).label(), e.done, column));
          }
        }
        md << make_figure(figures_dir, figure_stem(plan.name(), t.scenario(), column) + "_ablation",
                          t.scenario() +
                              " ablations: " + (column == "return" ? "training return" : column) +
                              ", mean ± 1 std over seeds",
                          column, ablation_curves, report);
      }
    }
  }

  for (const auto& inc : plan.include()) {
    md << "<!-- included from " << inc << " -->\n" << trimmed(read_file(inc)) << "\n\n";
  }
  if (plan.link_size() > 0) {
    md << "## Notes\n\n";
    for (const auto& page : plan.link()) {
      const std::string target =
          std::filesystem::path(page).lexically_relative(results_dir).string();
      md << "- [" << first_heading(read_file(page), page) << "](" << target << ")\n";
    }
    md << "\n";
  }

  md << "## Per-seed results\n\n";
  for (int ti = 0; ti < plan.task_size(); ++ti) {
    md << "### " << plan.task(ti).scenario() << "\n\n";
    per_seed_table(md, plan, ti, gather(lp, ti));
  }

  md << "## Runs\n\n`cimarl` below is `" << exe
     << "`. Every run: `train` (or `train --resume "
        "RUN --episodes E --no-progress` for a run stopped part-way), then `eval` (and each "
        "extra evaluation), whose last stdout line is `RUN.eval.json` (`RUN.eval.LABEL.json`); "
        "logs in `RUN.log`, the binaries that trained it in `RUN/trained_by.jsonl`.\n\n"
     << "| task | entry | group | config | --set | seeds | episodes |\n"
     << "|---|---|---|---|---|---|---:|\n";
  std::vector<std::string> commands;
  for (int ti = 0; ti < plan.task_size(); ++ti) {
    for (const auto& e : gather(lp, ti).entries) {
      const RunSpec& r0 = *e.runs.front();
      std::string sets, seeds;
      for (const auto& s : r0.sets) sets += (sets.empty() ? "`" : ", `") + s + "`";
      for (const RunSpec* r : e.runs) {
        seeds += (seeds.empty() ? "" : ", ") + std::to_string(r->seed);
        commands.push_back("cimarl " + shell_join(train_args(*r)));
        commands.push_back("cimarl " + shell_join(eval_args(*r, plan)));
        for (size_t k = 0; k < r->extra_evals.size(); ++k) {
          commands.push_back("cimarl " + shell_join(eval_args(*r, plan, static_cast<int>(k))));
        }
      }
      md << "| " << plan.task(ti).scenario() << " | " << plan.entry(e.entry).label() << " | "
         << Entry::Group_Name(plan.entry(e.entry).group()) << " | `" << r0.config << "` | " << sets
         << " | " << seeds << " | " << r0.episodes << " |\n";
    }
  }
  md << "\n<details><summary>All commands</summary>\n\n```\n";
  for (const auto& c : commands) md << c << "\n";
  md << "```\n\n</details>\n";
  if (!report.figures_ok) {
    md << "\n**Figures missing: " << report.figures_problem << ".**\n";
  }
  const std::filesystem::path parent = std::filesystem::path(lp.results).parent_path();
  if (!parent.empty()) make_dirs(parent.string());
  write_file_atomic(lp.results, md.str());
  return report;
}

}  // namespace cimarl::experiment
