#include "cli/report/charts.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <regex>

#include "common/tensorboard/tags.h"

namespace cimarl::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kEnvSteps = "env steps";

// A tag with its agent number taken out: "train/agent2/q" -> ("train/agent*/q", "agent2").
std::pair<std::string, std::string> agent_key(const std::string& tag) {
  static const std::regex kAgent("(^|/)agent([0-9]+)(/|$)");
  std::smatch m;
  if (!std::regex_search(tag, m, kAgent)) return {tag, ""};
  const std::string key = m.prefix().str() + m[1].str() + "agent*" + m[3].str() + m.suffix().str();
  return {key, "agent" + m[2].str()};
}

std::string group_of(const std::string& tag) { return tag.substr(0, tag.find('/')); }

int group_rank(const std::string& group) {
  static const char* const kOrder[] = {"train", "eval", "eval2", "explore", "system"};
  for (int i = 0; i < 5; ++i) {
    if (group == kOrder[i]) return i;
  }
  return 5;
}

bool same_line(const Line& a, const std::vector<double>& x, const std::vector<double>& y) {
  if (a.x.size() != x.size()) return false;
  for (size_t i = 0; i < x.size(); ++i) {
    if (a.x[i] != x[i]) return false;
    const double scale = std::max(1.0, std::max(std::abs(a.y[i]), std::abs(y[i])));
    if (!(std::abs(a.y[i] - y[i]) <= 1e-5 * scale)) return false;
  }
  return true;
}

// Tag -> its lines, kept in the order tags first appear.
class TagLines {
 public:
  void add(const std::string& tag, const std::string& source, std::vector<double> x,
           std::vector<double> y) {
    if (x.empty()) return;
    auto [it, added] = index_.try_emplace(tag, tags_.size());
    if (added) tags_.push_back({tag, {}});
    std::vector<Line>& lines = tags_[it->second].second;
    for (const Line& l : lines) {
      if (same_line(l, x, y)) return;  // the same numbers written twice
    }
    lines.push_back({source, std::move(x), std::move(y)});
  }
  const std::vector<std::pair<std::string, std::vector<Line>>>& tags() const { return tags_; }

 private:
  std::map<std::string, size_t> index_;
  std::vector<std::pair<std::string, std::vector<Line>>> tags_;
};

// The column of `tag`'s evaluation schedule ("eval/coverage" -> "eval/episode",
// "eval2/success_rate" -> "eval2/episode"), or -1 for a column that is no evaluation's.
int evaluation_episode_column(const MetricsTable& t, const std::string& tag) {
  const std::string group = group_of(tag);
  if (group == tag || group.rfind("eval", 0) != 0 ||
      group.find_first_not_of("0123456789", 4) != std::string::npos) {
    return -1;
  }
  return t.column_of(group + "/episode");
}

void add_csv_lines(const MetricsTable& t, TagLines* out) {
  const int steps = t.column_of("env_steps");
  if (steps < 0) return;
  for (size_t c = 0; c < t.columns.size(); ++c) {
    const std::string tag = csv_column_tag(t.columns[c]);
    if (tag.empty()) continue;
    // An evaluation's columns repeat its last result on every row: one point per evaluation,
    // at the row where it first appears.
    const int eval_episode = evaluation_episode_column(t, tag);
    if (static_cast<int>(c) == eval_episode) continue;
    std::vector<double> x, y;
    double last_eval = 0;
    for (const auto& row : t.rows) {
      if (eval_episode >= 0) {
        const double e = row[static_cast<size_t>(eval_episode)];
        if (e == 0 || e == last_eval) continue;
        last_eval = e;
      }
      x.push_back(row[static_cast<size_t>(steps)]);
      y.push_back(row[c]);
    }
    out->add(tag, "metrics.csv", std::move(x), std::move(y));
  }
}

std::vector<ChartGroup> group_charts(const TagLines& tags) {
  std::vector<ChartGroup> groups;
  std::map<std::string, std::pair<size_t, size_t>> chart_of;  // key -> (group, chart)
  for (const auto& [tag, lines] : tags.tags()) {
    const auto [key, agent] = agent_key(tag);
    auto it = chart_of.find(key);
    if (it == chart_of.end()) {
      const std::string name = group_of(tag);
      auto g = std::find_if(groups.begin(), groups.end(),
                            [&](const ChartGroup& x) { return x.name == name; });
      if (g == groups.end()) g = groups.insert(groups.end(), ChartGroup{name, {}});
      g->charts.push_back({key, kEnvSteps, {}});
      it = chart_of
               .emplace(key, std::make_pair(static_cast<size_t>(g - groups.begin()),
                                            g->charts.size() - 1))
               .first;
    }
    Chart& chart = groups[it->second.first].charts[it->second.second];
    for (Line l : lines) {
      if (!agent.empty()) l.label += " " + agent;
      chart.lines.push_back(std::move(l));
    }
  }
  std::stable_sort(groups.begin(), groups.end(), [](const ChartGroup& a, const ChartGroup& b) {
    const int ra = group_rank(a.name), rb = group_rank(b.name);
    return ra != rb ? ra < rb : (ra == 4 && a.name < b.name);
  });
  return groups;
}

std::vector<double> column(const StatusLog& log, int f) {
  std::vector<double> v;
  v.reserve(log.rows.size());
  for (const auto& row : log.rows) v.push_back(f >= 0 ? row[static_cast<size_t>(f)] : kNaN);
  return v;
}

// The chart a status field is drawn in: "policy_lag" for policy_lag.p50, "restarts" for
// worker_restarts, else the field.
std::string status_chart_of(const std::string& field) {
  const size_t dot = field.find('.');
  if (dot != std::string::npos) return field.substr(0, dot);
  const std::string restarts = "_restarts";
  if (field.size() > restarts.size() &&
      field.compare(field.size() - restarts.size(), restarts.size(), restarts) == 0) {
    return "restarts";
  }
  return field;
}

// Rank of a status field in status_field_order (lower first): the first prefix it has.
int status_rank(const std::string& field) {
  static const char* const kPrefixes[] = {
      "env_steps",    "episodes",        "updates",         "policy_version",  "policy_lag",
      "learner_wait", "replay_size",     "samples",         "transition",      "episode_",
      "dropped",      "worker_restarts", "replay_restarts", "learner_restarts"};
  int rank = 0;
  for (const char* p : kPrefixes) {
    if (field.rfind(p, 0) == 0) return rank;
    ++rank;
  }
  return rank;
}

}  // namespace

std::string csv_column_tag(const std::string& column) {
  if (column == "episode" || column == "env_steps") return "";
  if (column == "updates" || column == "wall_s") return "system/" + column;
  return metric_tag(column);
}

std::vector<ChartGroup> learning_curves(const RunData& run) {
  TagLines tags;
  if (run.metrics) add_csv_lines(*run.metrics, &tags);
  for (const RoleScalars& role : run.tensorboard) {
    for (const ScalarSeries& s : role.series) tags.add(s.tag, "tb/" + role.role, s.x, s.y);
  }
  return group_charts(tags);
}

std::vector<double> derived_rate(const StatusLog& log, const std::string& counter) {
  const std::vector<double> t = column(log, log.field_of("time_s"));
  const std::vector<double> c = column(log, log.field_of(counter));
  std::vector<double> rate(t.size(), kNaN);
  for (size_t i = 1; i < t.size(); ++i) {
    const double dt = t[i] - t[i - 1];
    if (dt > 0 && std::isfinite(c[i]) && std::isfinite(c[i - 1]) && c[i] >= c[i - 1]) {
      rate[i] = (c[i] - c[i - 1]) / dt;
    }
  }
  return rate;
}

std::vector<size_t> status_field_order(const StatusLog& log) {
  std::vector<size_t> order;
  for (size_t f = 0; f < log.fields.size(); ++f) {
    if (log.fields[f] != "time_s") order.push_back(f);
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return status_rank(log.fields[a]) < status_rank(log.fields[b]);
  });
  return order;
}

std::vector<Chart> status_charts(const StatusLog& log) {
  const int time = log.field_of("time_s");
  if (time < 0 || log.rows.empty()) return {};
  const std::vector<double> t = column(log, time);
  std::vector<Chart> charts;
  for (const char* counter : {"env_steps", "updates"}) {
    if (log.field_of(counter) < 0) continue;
    charts.push_back({std::string(counter) + " per s",
                      "time (s)",
                      {{"status.jsonl", t, derived_rate(log, counter)}}});
  }
  std::map<std::string, size_t> index;
  for (size_t f : status_field_order(log)) {
    const std::string name = status_chart_of(log.fields[f]);
    auto [it, added] = index.try_emplace(name, charts.size());
    if (added) charts.push_back({name, "time (s)", {}});
    const std::string& field = log.fields[f];
    const std::string label = name == field ? "status.jsonl" : field;
    charts[it->second].lines.push_back({label, t, column(log, static_cast<int>(f))});
  }
  return charts;
}

}  // namespace cimarl::report
