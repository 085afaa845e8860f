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

#include "cli/experiment/process.h"
#include "cli/experiment/run_files.h"
#include "cli/experiment/stats.h"
#include "common/files.h"
#include "common/machine.h"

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

// The finished runs of one entry on one task.
struct EntryResults {
  int entry = 0;
  std::vector<const RunSpec*> runs;  // all seeds
  std::vector<const RunSpec*> done;  // with an evaluation
  std::vector<double> coverage, distance, ret;
};

std::vector<EntryResults> gather(const LoadedPlan& lp, int task) {
  std::vector<EntryResults> out;
  std::map<int, size_t> index;
  for (const auto& r : lp.runs) {
    if (r.task != task) continue;
    if (index.count(r.entry) == 0) {
      index[r.entry] = out.size();
      out.emplace_back();
      out.back().entry = r.entry;
    }
    EntryResults& e = out[index[r.entry]];
    e.runs.push_back(&r);
    std::optional<EvalResult> ev;
    try {
      ev = read_eval(r);
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "[experiment] %s: %s (counted as missing)\n", r.name().c_str(),
                   ex.what());
    }
    if (!ev) continue;
    e.done.push_back(&r);
    e.coverage.push_back(ev->coverage_mean);
    e.distance.push_back(ev->distance_mean);
    e.ret.push_back(ev->return_mean);
  }
  return out;
}

std::string seeds_text(const EntryResults& e) {
  if (e.done.size() == e.runs.size()) return std::to_string(e.runs.size());
  return "n = " + std::to_string(e.done.size()) + " of " + std::to_string(e.runs.size()) + " seeds";
}

std::string mean_std_text(const std::vector<double>& x) {
  if (x.empty()) return "not run";
  if (x.size() == 1) return num(x[0]) + " ± n/a";
  return num(mean(x)) + " ± " + num(sample_std(x));
}

const PaperFigure* paper_of(const Task& t, const std::string& label) {
  for (const auto& p : t.paper()) {
    if (p.label() == label) return &p;
  }
  return nullptr;
}

// The paper's differences: coverage (x - c) / c, distance (c - x) / c, so negative is worse.
std::string coverage_diff(double x, double ref) { return percent_text(x - ref, ref); }
std::string distance_diff(double x, double ref) { return percent_text(ref - x, ref); }

void comparison_tables(std::ostringstream& md, const LoadedPlan& lp, int task,
                       const std::vector<EntryResults>& entries, Entry::Group group,
                       const EntryResults& ref) {
  const Plan& plan = lp.plan;
  const Task& t = plan.task(task);
  const std::string& ref_label = plan.entry(ref.entry).label();
  const PaperFigure* ref_paper = paper_of(t, ref_label);
  const bool has_ref = !ref.coverage.empty();
  std::vector<const EntryResults*> rows;
  if (group == Entry::ABLATION) rows.push_back(&ref);
  for (const auto& e : entries) {
    if (plan.entry(e.entry).group() == group) rows.push_back(&e);
  }
  // The paper's columns only where the plan gives the paper's figures for these entries.
  bool show_paper = false;
  for (const EntryResults* e : rows) {
    show_paper |= e->entry != ref.entry && paper_of(t, plan.entry(e->entry).label()) != nullptr;
  }
  const std::string vs = " | vs " + ref_label;
  const std::string paper_head = show_paper ? " | paper | paper vs " + ref_label : "";
  md << "| entry | seeds | coverage" << vs << paper_head << " | distance" << vs << paper_head
     << " |\n|---|---|---:|---:" << (show_paper ? "|---:|---:" : "")
     << "|---:|---:" << (show_paper ? "|---:|---:" : "") << "|\n";
  for (const EntryResults* e : rows) {
    const Entry& en = plan.entry(e->entry);
    const bool is_ref = e->entry == ref.entry;
    const PaperFigure* p = paper_of(t, en.label());
    const bool has = !e->coverage.empty();
    auto ours = [&](const std::vector<double>& x, const std::vector<double>& rx, bool coverage) {
      if (is_ref) return std::string("—");
      if (!has || !has_ref) return std::string("n/a");
      return coverage ? coverage_diff(mean(x), mean(rx)) : distance_diff(mean(x), mean(rx));
    };
    auto paper = [&](bool coverage) -> std::pair<std::string, std::string> {
      if (p == nullptr) return {"", ""};
      const double v = coverage ? p->coverage() : p->distance();
      if (is_ref || ref_paper == nullptr) return {num(v, 2), is_ref ? "—" : ""};
      const double r = coverage ? ref_paper->coverage() : ref_paper->distance();
      return {num(v, 2), coverage ? coverage_diff(v, r) : distance_diff(v, r)};
    };
    auto paper_cells = [&](bool coverage) {
      if (!show_paper) return std::string();
      const auto p = paper(coverage);
      return " | " + p.first + " | " + p.second;
    };
    md << "| " << en.label() << (is_ref ? " (reference)" : "") << " | " << seeds_text(*e) << " | "
       << mean_std_text(e->coverage) << " | " << ours(e->coverage, ref.coverage, true)
       << paper_cells(true) << " | " << mean_std_text(e->distance) << " | "
       << ours(e->distance, ref.distance, false) << paper_cells(false) << " |\n";
  }
  md << "\nWelch's t-test of " << ref_label
     << " against each entry on the per-seed means (t > 0: " << ref_label
     << " larger; df by Welch-Satterthwaite; p two-sided):\n\n"
     << "| " << ref_label << " vs | coverage t | df | p | distance t | df | p |\n"
     << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const EntryResults* e : rows) {
    if (e->entry == ref.entry) continue;
    md << "| " << plan.entry(e->entry).label() << " |";
    for (const auto& [ours, theirs] : {std::make_pair(&ref.coverage, &e->coverage),
                                       std::make_pair(&ref.distance, &e->distance)}) {
      const WelchResult w = welch_t_test(*ours, *theirs);
      if (w.valid) {
        md << " " << num(w.t, 2) << " | " << num(w.df, 1) << " | " << sig(w.p) << " |";
      } else {
        md << " n/a | | |";
      }
    }
    md << "\n";
  }
  bool any_missing = false;
  for (const EntryResults* e : rows) any_missing |= e->done.size() < 2;
  if (any_missing) md << "\n(n/a: a t-test needs at least 2 finished seeds on each side.)\n";
  md << "\n";
}

struct Curve {
  std::string label;
  std::vector<int64_t> episode;
  std::vector<double> mean, std;
  std::vector<int> n;
};

Curve mean_curve(const std::string& label, const std::vector<const RunSpec*>& runs) {
  std::map<int64_t, std::vector<double>> at;
  for (const RunSpec* r : runs) {
    for (const CurvePoint& p : read_curve(r->dir, "return")) at[p.episode].push_back(p.value);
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

// Writes <figures>/<stem>.dat and .gp and runs gnuplot for .png and .svg. Returns the
// Markdown that shows the figure, or says why there is none.
std::string make_figure(const std::string& figures_dir, const std::string& stem,
                        const std::string& title, const std::vector<Curve>& curves,
                        ResultsReport& report) {
  std::vector<const Curve*> drawn;
  for (const auto& c : curves) {
    if (!c.episode.empty()) drawn.push_back(&c);
  }
  if (drawn.empty()) return "(no learning curve yet: no finished run with a metrics.csv)\n\n";
  std::ostringstream dat;
  dat << "# " << title << "\n# per entry: episode, mean return over seeds, std, seeds\n";
  for (size_t i = 0; i < drawn.size(); ++i) {
    dat << "# " << drawn[i]->label << "\n";
    for (size_t j = 0; j < drawn[i]->episode.size(); ++j) {
      dat << drawn[i]->episode[j] << " " << drawn[i]->mean[j] << " " << drawn[i]->std[j] << " "
          << drawn[i]->n[j] << "\n";
    }
    dat << "\n\n";
  }
  std::ostringstream gp;
  gp << "# " << title << " (written by cimarl experiment; run in this directory)\n"
     << "set title " << gp_quoted(title) << " noenhanced\n"
     << "set xlabel 'training episodes'\nset ylabel 'episode return (mean of the last logged "
        "episodes)'\n"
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
  const std::string caption = "![" + title + "](figures/" + stem + ".png)\n\n[SVG](figures/" +
                              stem + ".svg), data `figures/" + stem + ".dat`, script `figures/" +
                              stem + ".gp`. Line: mean over finished seeds; band: ± one " +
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

std::string run_cell(const RunSpec& r) {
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
    return num(ev->coverage_mean) + " / " + num(ev->distance_mean) + " (" + wall + budget + ")";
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

void per_seed_table(std::ostringstream& md, const Plan& plan,
                    const std::vector<EntryResults>& entries) {
  std::set<int64_t> seeds;
  for (const auto& e : entries) {
    for (const RunSpec* r : e.runs) seeds.insert(r->seed);
  }
  md << "| entry |";
  for (int64_t s : seeds) md << " seed " << s << " |";
  md << "\n|---|";
  for (size_t i = 0; i < seeds.size(); ++i) md << "---:|";
  md << "\n";
  for (const auto& e : entries) {
    md << "| " << plan.entry(e.entry).label() << " |";
    for (int64_t s : seeds) {
      const RunSpec* run = nullptr;
      for (const RunSpec* r : e.runs) {
        if (r->seed == s) run = r;
      }
      md << " " << (run ? run_cell(*run) : "") << " |";
    }
    md << "\n";
  }
  md << "\n";
}

}  // namespace

std::string percent_text(double difference, double ref) {
  if (ref == 0) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%+.2f%%", 100 * difference / ref);
  return buf;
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
     << (report.runs_done < report.runs_total ? " (partial results)" : "") << ". Commit "
     << commit_text() << "; machine " << cpu_model() << ", " << cpu_count() << " cores; runs in `"
     << lp.out << "`, " << lp.jobs << " at a time, one update thread each.\n\n"
     << "Each run trains with `cimarl train` for the task's episodes, then `cimarl eval` runs "
     << plan.eval_episodes() << " greedy test episodes (seed " << plan.eval_seed()
     << "). Tables: mean ± standard deviation over seeds of the per-seed means (n - 1). "
     << "Differences relative to " << plan.entry(ref_index).label()
     << " as in the paper: coverage (x - c) / c, distance (c - x) / c, so negative is worse.\n\n";

  for (int ti = 0; ti < plan.task_size(); ++ti) {
    const Task& t = plan.task(ti);
    const std::vector<EntryResults> entries = gather(lp, ti);
    const EntryResults* ref = nullptr;
    bool has_ablation = false;
    for (const auto& e : entries) {
      if (e.entry == ref_index) ref = &e;
      has_ablation |= plan.entry(e.entry).group() == Entry::ABLATION;
    }
    md << "## " << t.scenario() << (t.title().empty() ? "" : " (" + t.title() + ")") << "\n\n"
       << t.episodes() << " training episodes per run.\n\n";
    comparison_tables(md, lp, ti, entries, Entry::MAIN, *ref);
    std::vector<Curve> main_curves, ablation_curves;
    for (const auto& e : entries) {
      const Entry& en = plan.entry(e.entry);
      Curve c = mean_curve(en.label(), e.done);
      if (en.group() == Entry::MAIN) main_curves.push_back(c);
      if (en.group() == Entry::ABLATION || e.entry == ref_index) ablation_curves.push_back(c);
    }
    md << make_figure(figures_dir, t.scenario() + "_return",
                      t.scenario() + ": training return, mean ± 1 std over seeds", main_curves,
                      report);
    if (has_ablation) {
      md << "### " << t.scenario() << ": ablations\n\n";
      comparison_tables(md, lp, ti, entries, Entry::ABLATION, *ref);
      md << make_figure(figures_dir, t.scenario() + "_return_ablation",
                        t.scenario() + " ablations: training return, mean ± 1 std over seeds",
                        ablation_curves, report);
    }
  }

  for (const auto& inc : plan.include()) {
    md << "<!-- included from " << inc << " -->\n" << trimmed(read_file(inc)) << "\n\n";
  }

  md << "## Per-seed results\n\nCoverage / distance of each run's evaluation (wall time of "
        "training and evaluation).\n\n";
  for (int ti = 0; ti < plan.task_size(); ++ti) {
    md << "### " << plan.task(ti).scenario() << "\n\n";
    per_seed_table(md, plan, gather(lp, ti));
  }

  md << "## Runs\n\n`cimarl` below is `" << exe
     << "`. Every run: `train` (or `train --resume "
        "RUN --episodes E --no-progress` for a run stopped part-way), then `eval`, whose last "
        "stdout line is `RUN.eval.json`; logs in `RUN.log`.\n\n"
     << "| task | entry | group | config | --set | seeds | episodes |\n"
     << "|---|---|---|---|---|---|---:|\n";
  std::vector<std::string> commands;
  for (int ti = 0; ti < plan.task_size(); ++ti) {
    for (const auto& e : gather(lp, ti)) {
      const RunSpec& r0 = *e.runs.front();
      std::string sets, seeds;
      for (const auto& s : r0.sets) sets += (sets.empty() ? "`" : ", `") + s + "`";
      for (const RunSpec* r : e.runs) {
        seeds += (seeds.empty() ? "" : ", ") + std::to_string(r->seed);
        commands.push_back("cimarl " + shell_join(train_args(*r)));
        commands.push_back("cimarl " + shell_join(eval_args(*r, plan)));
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
