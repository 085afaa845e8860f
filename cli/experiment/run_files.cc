#include "cli/experiment/run_files.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/config.h"
#include "common/files.h"

namespace cimarl::experiment {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

}  // namespace

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kDone:
      return "done";
    case RunStatus::kEvaluate:
      return "evaluate";
    case RunStatus::kResume:
      return "resume";
    case RunStatus::kNew:
      return "new";
  }
  return "?";
}

int64_t latest_checkpoint_episodes(const std::string& run_dir) {
  int64_t best = -1;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir + "/checkpoints", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.size() <= 8 || name.rfind("ckpt-", 0) != 0 ||
        name.compare(name.size() - 3, 3, ".pb") != 0) {
      continue;
    }
    try {
      best = std::max<int64_t>(best, std::stoll(name.substr(5, name.size() - 8)));
    } catch (const std::exception&) {
    }
  }
  return best;
}

namespace {

bool has_file(const std::string& path) {
  std::error_code ec;
  return std::filesystem::file_size(path, ec) > 0 && !ec;
}

}  // namespace

std::vector<int> missing_evals(const RunSpec& run) {
  std::vector<int> out;
  if (!has_file(run.eval_path())) out.push_back(-1);
  for (size_t k = 0; k < run.extra_evals.size(); ++k) {
    if (!has_file(run.eval_path(run.extra_evals[k].label))) out.push_back(static_cast<int>(k));
  }
  return out;
}

RunStatus run_status(const RunSpec& run) {
  const int64_t ckpt = latest_checkpoint_episodes(run.dir);
  if (has_file(run.eval_path())) {
    // Evaluated: an extra evaluation added to the plan later runs on the run's checkpoint,
    // whatever its budget; without a checkpoint there is nothing to run it on.
    return missing_evals(run).empty() || ckpt < 0 ? RunStatus::kDone : RunStatus::kEvaluate;
  }
  if (ckpt >= run.episodes) return RunStatus::kEvaluate;
  if (ckpt >= 0) return RunStatus::kResume;
  return RunStatus::kNew;
}

int64_t last_logged_episode(const std::string& run_dir) {
  std::ifstream in(run_dir + "/metrics.csv", std::ios::binary);
  if (!in) return 0;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff start = std::max<std::streamoff>(0, size - 4096);
  in.seekg(start);
  std::string tail((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Complete lines only: a row being written has no newline yet.
  const size_t end = tail.find_last_of('\n');
  if (end == std::string::npos) return 0;
  std::stringstream lines(tail.substr(0, end));
  int64_t last = 0;
  std::string line;
  while (std::getline(lines, line)) {
    try {
      last = std::stoll(line);
    } catch (const std::exception&) {
      // the header, or the first line cut by the 4 KiB window
    }
  }
  return last;
}

std::vector<CurvePoint> read_curve(const std::string& run_dir, const std::string& column) {
  std::ifstream in(run_dir + "/metrics.csv");
  std::string line;
  if (!in || !std::getline(in, line)) return {};
  const std::vector<std::string> header = split_csv(line);
  // A periodic evaluation's column is read at the episodes of its evaluations.
  const size_t slash = column.find('/');
  const std::string x_name =
      slash == std::string::npos ? "episode" : column.substr(0, slash) + "/episode";
  int episode_col = -1, x_col = -1, value_col = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "episode") episode_col = static_cast<int>(i);
    if (header[i] == x_name) x_col = static_cast<int>(i);
    if (header[i] == column) value_col = static_cast<int>(i);
  }
  if (x_col < 0) x_col = episode_col;
  if (x_col < 0 || value_col < 0) return {};
  const bool periodic = x_col != episode_col;
  std::map<int64_t, double> by_episode;
  while (std::getline(in, line)) {
    if (line.rfind("episode,", 0) == 0) continue;  // a header repeated by an appending writer
    const std::vector<std::string> cells = split_csv(line);
    if (static_cast<int>(cells.size()) <= std::max(x_col, value_col)) continue;
    try {
      const int64_t x = static_cast<int64_t>(std::stod(cells[static_cast<size_t>(x_col)]));
      if (periodic && x <= 0) continue;  // no evaluation yet
      by_episode[x] = std::stod(cells[static_cast<size_t>(value_col)]);
    } catch (const std::exception&) {
    }
  }
  std::vector<CurvePoint> out;
  out.reserve(by_episode.size());
  for (const auto& [e, v] : by_episode) out.push_back({e, v});
  return out;
}

int64_t logging_period(const std::string& run_dir, const std::string& column) {
  const std::string path = run_dir + "/config.pbtxt";
  if (!std::filesystem::is_regular_file(path)) return 0;
  try {
    const config::TrainConfig t = load_config_file(path).train();
    if (column.rfind("eval/", 0) == 0) return t.eval_every_episodes();
    if (column.rfind("eval2/", 0) == 0) return t.eval2_every_episodes();
    return t.log_every_episodes();
  } catch (const std::exception&) {
    return 0;
  }
}

const EvalMetric* EvalResult::metric(const std::string& name) const {
  for (const auto& m : metrics) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

EvalResult parse_eval_json(const std::string& line, const std::string& origin) {
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(line);
  } catch (const std::exception& e) {
    throw std::runtime_error(origin + ": not one JSON object (" + e.what() + "): '" + line + "'");
  }
  EvalResult r;
  try {
    if (!j.is_object()) throw std::runtime_error("not a JSON object");
    // The metrics: every key M_mean with an M_std beside it (return_mean has none).
    const std::string suffix = "_mean";
    for (const auto& [key, value] : j.items()) {
      if (key.size() <= suffix.size() ||
          key.compare(key.size() - suffix.size(), suffix.size(), suffix) != 0) {
        continue;
      }
      const std::string name = key.substr(0, key.size() - suffix.size());
      if (!j.contains(name + "_std")) continue;
      r.metrics.push_back({name, value.get<double>(), j.at(name + "_std").get<double>()});
    }
    if (r.metrics.empty()) throw std::runtime_error("no metric (no key M_mean with M_std)");
    r.return_mean = j.value("return_mean", 0.0);
    r.episodes = j.at("episodes").get<int64_t>();
    r.scenario = j.value("scenario", "");
    r.algorithm = j.value("algorithm", "");
  } catch (const std::exception& e) {
    throw std::runtime_error(origin + ": " + e.what());
  }
  return r;
}

std::optional<EvalResult> read_eval(const RunSpec& run, int extra) {
  const std::string path =
      extra < 0 ? run.eval_path()
                : run.eval_path(run.extra_evals.at(static_cast<size_t>(extra)).label);
  if (!has_file(path)) return std::nullopt;
  std::string text = read_file(path);
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return parse_eval_json(text, path);
}

std::string describe_eval(const EvalResult& r) {
  std::string out;
  char buf[64];
  for (const auto& m : r.metrics) {
    std::snprintf(buf, sizeof buf, "%.3f", m.mean);
    out += (out.empty() ? "" : ", ") + m.name + " " + buf;
  }
  return out;
}

std::vector<BuildRecord> read_trained_by(const std::string& run_dir) {
  std::vector<BuildRecord> out;
  std::ifstream in(run_dir + "/trained_by.jsonl");
  for (std::string line; std::getline(in, line);) {
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      out.push_back(
          {j.value("commit", "unknown"), j.value("describe", "unknown"), j.value("command", "")});
    } catch (const std::exception&) {
      // a line cut by a crash: the others still count
    }
  }
  return out;
}

WallTime read_wall(const RunSpec& run) {
  WallTime w;
  std::ifstream in(run.wall_path());
  if (!in) return w;
  try {
    nlohmann::json j;
    in >> j;
    w.train_s = j.value("train_s", 0.0);
    w.eval_s = j.value("eval_s", 0.0);
  } catch (const std::exception&) {
  }
  return w;
}

void add_wall(const RunSpec& run, double train_s, double eval_s) {
  WallTime w = read_wall(run);
  nlohmann::json j;
  j["train_s"] = w.train_s + train_s;
  j["eval_s"] = w.eval_s + eval_s;
  write_file_atomic(run.wall_path(), j.dump() + "\n");
}

std::string duration_text(double s) {
  if (s < 0) return "?";
  const long long t = std::llround(s);
  char buf[64];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%llds", t);
  }
  return buf;
}

}  // namespace cimarl::experiment
