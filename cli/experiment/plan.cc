#include "cli/experiment/plan.h"

#include <algorithm>
#include <tuple>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "common/config.h"

namespace cimarl::experiment {
namespace {

namespace pb = google::protobuf;

std::string quoted(const std::string& s) { return "\"" + s + "\""; }

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size())) {
    s.replace(pos, from.size(), to);
  }
  return s;
}

// Throws naming the plan file, the message the field is in, the field and its value.
[[noreturn]] void fail(const std::string& path, const std::string& where, const std::string& field,
                       const std::string& value, const std::string& rule) {
  std::string msg = path + ": ";
  if (!where.empty()) msg += where + ": ";
  msg += "field " + field;
  if (!value.empty()) msg += " = " + value;
  msg += ": " + rule;
  throw PlanError(msg);
}

std::string entry_where(const Plan& plan, int i) {
  return "entry[" + std::to_string(i) + "] " + quoted(plan.entry(i).label());
}

std::string task_where(const Plan& plan, int i) {
  return "task[" + std::to_string(i) + "] " + quoted(plan.task(i).scenario());
}

bool runs_on(const Entry& e, const std::string& scenario) {
  if (e.tasks_size() == 0) return true;
  for (const auto& t : e.tasks()) {
    if (t == scenario) return true;
  }
  return false;
}

void check_plan(const Plan& plan, const std::string& path) {
  if (plan.name().empty()) fail(path, "", "name", "", "is required (it names the run directory)");
  if (label_slug(plan.name()) != plan.name()) {
    fail(path, "", "name", quoted(plan.name()), "use letters, digits, '.', '-' and '_' only");
  }
  if (plan.jobs() < 1) fail(path, "", "jobs", std::to_string(plan.jobs()), "must be >= 1");
  if (plan.eval_episodes() < 1) {
    fail(path, "", "eval_episodes", std::to_string(plan.eval_episodes()), "must be >= 1");
  }
  if (plan.eval_seed() < 0) {
    fail(path, "", "eval_seed", std::to_string(plan.eval_seed()), "must be >= 0");
  }
  if (plan.has_results() && plan.results().empty()) {
    fail(path, "", "results", "\"\"",
         "must name a file (leave it out for docs/results/<name>/RESULTS.md)");
  }
  if (plan.task_size() == 0) fail(path, "", "task", "", "is empty: give at least one task");
  if (plan.entry_size() == 0) fail(path, "", "entry", "", "is empty: give at least one entry");

  std::set<std::string> scenarios;
  for (int i = 0; i < plan.task_size(); ++i) {
    const Task& t = plan.task(i);
    const std::string where = task_where(plan, i);
    if (t.scenario().empty()) fail(path, where, "scenario", "", "is required");
    if (label_slug(t.scenario()) != t.scenario()) {
      fail(path, where, "scenario", quoted(t.scenario()), "not a scenario name");
    }
    if (!scenarios.insert(t.scenario()).second) {
      fail(path, where, "scenario", quoted(t.scenario()), "appears in two tasks");
    }
    if (t.episodes() < 1) {
      fail(path, where, "episodes", std::to_string(t.episodes()), "must be >= 1");
    }
    if (label_slug(t.eval_label()) != t.eval_label()) {
      fail(path, where, "eval_label", quoted(t.eval_label()),
           "use letters, digits, '.', '-' and '_' only");
    }
    std::set<std::string> eval_labels = {t.eval_label()};
    for (const ExtraEval& x : t.extra_eval()) {
      if (x.label().empty() || label_slug(x.label()) != x.label()) {
        fail(path, where, "extra_eval.label", quoted(x.label()),
             "is required: letters, digits, '.', '-' and '_' only (it names a file)");
      }
      if (!eval_labels.insert(x.label()).second) {
        fail(path, where, "extra_eval.label", quoted(x.label()),
             "names two evaluations (eval_label and extra_eval labels must differ)");
      }
      if (x.set_size() == 0) {
        fail(path, where, "extra_eval.set", "[]",
             "is empty: an extra evaluation changes env fields (e.g. env.fidelity=dynamic)");
      }
      for (const auto& set : x.set()) {
        if (set.rfind("env.", 0) != 0 || set.find('=') == std::string::npos) {
          fail(path, where, "extra_eval.set", quoted(set),
               "must be env.<field>=<value> (`cimarl eval --set` changes env fields only)");
        }
      }
    }
    if (!t.speed_metric().empty() && !t.has_speed_level()) {
      fail(path, where, "speed_level", "", "is required with speed_metric");
    }
    if (t.speed_metric().empty() && t.has_speed_level()) {
      fail(path, where, "speed_metric", "", "is required with speed_level (a metrics.csv column)");
    }
    std::set<std::string> curves;
    for (const auto& c : t.curve()) {
      if (c.empty()) fail(path, where, "curve", "\"\"", "must name a metrics.csv column");
      if (!curves.insert(c).second) fail(path, where, "curve", quoted(c), "given twice");
    }
  }

  std::set<std::string> labels, slugs;
  int references = 0;
  for (int i = 0; i < plan.entry_size(); ++i) {
    const Entry& e = plan.entry(i);
    const std::string where = entry_where(plan, i);
    if (e.label().empty()) fail(path, where, "label", "", "is required");
    if (!labels.insert(e.label()).second) {
      fail(path, where, "label", quoted(e.label()), "appears in two entries");
    }
    if (!slugs.insert(label_slug(e.label())).second) {
      fail(path, where, "label", quoted(e.label()),
           "gives the same directory name as another entry's (" + label_slug(e.label()) + ")");
    }
    if (e.config().empty()) fail(path, where, "config", "", "is required");
    if (e.seeds_size() == 0) fail(path, where, "seeds", "[]", "is empty: give at least one seed");
    std::set<int64_t> seeds;
    for (int64_t s : e.seeds()) {
      if (s < 0) fail(path, where, "seeds", std::to_string(s), "must be >= 0");
      if (!seeds.insert(s).second) fail(path, where, "seeds", std::to_string(s), "given twice");
    }
    for (const auto& t : e.tasks()) {
      if (scenarios.count(t) == 0) {
        fail(path, where, "tasks", quoted(t), "no task has this scenario");
      }
    }
    if (e.reference()) {
      ++references;
      if (e.group() != Entry::MAIN) {
        fail(path, where, "reference", "true", "the reference must be in group MAIN");
      }
      for (const auto& t : plan.task()) {
        if (!runs_on(e, t.scenario())) {
          fail(path, where, "tasks", "",
               "the reference must run on every task (" + t.scenario() + " is missing)");
        }
      }
    }
  }
  if (references != 1) {
    fail(path, "", "entry.reference", std::to_string(references) + " entries",
         "exactly one entry must have reference: true");
  }
  for (int i = 0; i < plan.task_size(); ++i) {
    for (const auto& p : plan.task(i).paper()) {
      if (labels.count(p.label()) == 0) {
        fail(path, task_where(plan, i), "paper.label", quoted(p.label()),
             "no entry has this label");
      }
    }
  }
  for (const auto& inc : plan.include()) {
    if (!std::filesystem::is_regular_file(inc)) {
      fail(path, "", "include", quoted(inc), "no such file");
    }
  }
  for (const auto& page : plan.link()) {
    if (!std::filesystem::is_regular_file(page)) {
      fail(path, "", "link", quoted(page), "no such file");
    }
  }
}

void check_config(const LoadedPlan& lp, const RunSpec& run) {
  const std::string where = entry_where(lp.plan, run.entry) + " on task " + quoted(run.scenario);
  const std::string pattern = lp.plan.entry(run.entry).config();
  const std::string value =
      quoted(pattern) + (pattern != run.config ? " (" + quoted(run.config) + ")" : "");
  if (!std::filesystem::is_regular_file(run.config)) {
    fail(lp.path, where, "config", value, "no such file");
  }
  config::ExperimentConfig cfg;
  try {
    cfg = load_config_file(run.config);
    apply_overrides(cfg, run.sets);
    validate(cfg, run.config);
  } catch (const std::exception& e) {
    fail(lp.path, where, "config", value, e.what());
  }
  for (const ExtraEvalSpec& x : run.extra_evals) {
    try {
      config::ExperimentConfig extra = cfg;
      apply_overrides(extra, x.sets);
      validate(extra, run.config);
    } catch (const std::exception& e) {
      fail(lp.path, task_where(lp.plan, run.task) + " extra_eval " + quoted(x.label), "set", "",
           e.what());
    }
  }
  if (cfg.scenario() != run.scenario) {
    fail(lp.path, where, "config", value,
         "its scenario is " + quoted(cfg.scenario()) + ", the task's " + quoted(run.scenario));
  }
}

}  // namespace

std::string RunSpec::name() const {
  return scenario + "/" + label_slug(label) + "_s" + std::to_string(seed);
}

Plan parse_plan_text(const std::string& text, const std::string& origin) {
  Plan plan;
  pb::TextFormat::Parser parser;
  FirstParseError errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &plan)) throw PlanError(origin + ": " + errors.first());
  return plan;
}

std::string label_slug(const std::string& label) {
  std::string out;
  for (char c : label) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '-' || c == '_' || c == '.';
    out += keep ? c : '_';
  }
  return out;
}

LoadedPlan load_plan(const std::string& path, const PlanOverrides& overrides, bool check_configs) {
  std::ifstream in(path);
  if (!in) throw PlanError(path + ": cannot open plan file");
  std::stringstream ss;
  ss << in.rdbuf();
  LoadedPlan lp;
  lp.path = path;
  lp.plan = parse_plan_text(ss.str(), path);
  if (overrides.jobs > 0) lp.plan.set_jobs(overrides.jobs);
  check_plan(lp.plan, path);
  const Plan& plan = lp.plan;
  lp.out = !overrides.out.empty() ? overrides.out
           : plan.has_out()       ? plan.out()
                                  : "runs/experiment_" + plan.name();
  lp.results = !overrides.results.empty() ? overrides.results
               : plan.has_results()       ? plan.results()
                                          : "docs/results/" + plan.name() + "/RESULTS.md";
  lp.jobs = plan.jobs();
  for (int ti = 0; ti < plan.task_size(); ++ti) {
    const Task& t = plan.task(ti);
    for (int ei = 0; ei < plan.entry_size(); ++ei) {
      const Entry& e = plan.entry(ei);
      if (!runs_on(e, t.scenario())) continue;
      RunSpec base;
      base.task = ti;
      base.entry = ei;
      base.scenario = t.scenario();
      base.label = e.label();
      base.config = replace_all(e.config(), "{scenario}", t.scenario());
      base.episodes = t.episodes();
      for (const ExtraEval& x : t.extra_eval()) {
        base.extra_evals.push_back({x.label(), {x.set().begin(), x.set().end()}});
      }
      base.sets.emplace_back("train.threads=1");
      for (const auto& s : plan.set()) base.sets.push_back(s);
      for (const auto& s : t.set()) base.sets.push_back(s);
      for (const auto& s : e.set()) base.sets.push_back(s);
      if (check_configs) check_config(lp, base);
      for (int k = 0; k < e.seeds_size(); ++k) {
        RunSpec run = base;
        run.seed = e.seeds(k);
        run.seed_rank = k;
        run.dir = lp.out + "/" + run.name();
        lp.runs.push_back(run);
      }
    }
  }
  // Run order: the MAIN entries of every task before the ablations, task by task, and
  // seed by seed across the entries, so that a plan stopped half-way has its main tables
  // on their first seeds rather than all seeds of the first entries.
  std::stable_sort(lp.runs.begin(), lp.runs.end(), [&](const RunSpec& a, const RunSpec& b) {
    const int ga = plan.entry(a.entry).group(), gb = plan.entry(b.entry).group();
    return std::tie(ga, a.task, a.seed_rank, a.entry) < std::tie(gb, b.task, b.seed_rank, b.entry);
  });
  return lp;
}

std::vector<std::string> train_args(const RunSpec& run) {
  std::vector<std::string> a = {"train",      run.config,
                                "--seed",     std::to_string(run.seed),
                                "--episodes", std::to_string(run.episodes)};
  for (const auto& s : run.sets) {
    a.emplace_back("--set");
    a.push_back(s);
  }
  for (const char* s : {"--out", run.dir.c_str(), "--no-progress"}) a.emplace_back(s);
  return a;
}

std::vector<std::string> resume_args(const RunSpec& run) {
  return {"train",        "--resume", run.dir, "--episodes", std::to_string(run.episodes),
          "--no-progress"};
}

std::vector<std::string> eval_args(const RunSpec& run, const Plan& plan, int extra) {
  std::vector<std::string> a = {"eval",       run.dir,
                                "--episodes", std::to_string(plan.eval_episodes()),
                                "--seed",     std::to_string(plan.eval_seed()),
                                "--json"};
  if (extra >= 0) {
    for (const auto& s : run.extra_evals.at(static_cast<size_t>(extra)).sets) {
      a.emplace_back("--set");
      a.push_back(s);
    }
  }
  return a;
}

std::string shell_join(const std::vector<std::string>& args) {
  std::string out;
  for (const auto& a : args) {
    if (!out.empty()) out += ' ';
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLM"
                                         "NOPQRSTUVWXYZ0123456789_-.,/=:+@%") == std::string::npos;
    out += plain ? a : "'" + replace_all(a, "'", "'\\''") + "'";
  }
  return out;
}

}  // namespace cimarl::experiment
