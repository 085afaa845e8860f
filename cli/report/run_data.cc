#include "cli/report/run_data.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/files.h"
#include "common/tensorboard/event_reader.h"
#include "learner/checkpoint.h"

namespace cimarl::report {
namespace {

namespace fs = std::filesystem;

constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

// The lines of `text`; *unterminated is true when the last one has no newline.
std::vector<std::string> split_lines(const std::string& text, bool* unterminated) {
  std::vector<std::string> lines;
  size_t begin = 0;
  while (begin < text.size()) {
    const size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      lines.push_back(text.substr(begin));
      *unterminated = true;
      return lines;
    }
    std::string line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    begin = end + 1;
  }
  *unterminated = false;
  return lines;
}

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  size_t begin = 0;
  for (;;) {
    const size_t comma = line.find(',', begin);
    cells.push_back(line.substr(begin, comma == std::string::npos ? comma : comma - begin));
    if (comma == std::string::npos) return cells;
    begin = comma + 1;
  }
}

// The number in `cell`, or nullopt when it is not one whole number.
std::optional<double> parse_number(const std::string& cell) {
  if (cell.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) return std::nullopt;
  return v;
}

std::string where(const std::string& path, size_t line) {
  return path + ": line " + std::to_string(line);
}

// Keeps the rows `keep` of `rows`.
template <typename T>
std::vector<T> pick(const std::vector<T>& rows, const std::vector<size_t>& keep) {
  std::vector<T> out;
  out.reserve(keep.size());
  for (size_t i : keep) out.push_back(rows[i]);
  return out;
}

void flatten(const nlohmann::json& j, const std::string& prefix,
             std::vector<std::pair<std::string, double>>* out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    // Process ids and the ages of the counters: not counters.
    if (key == "pids" || key == "status_age_s" || key == "counters_from") continue;
    if (it->is_object()) {
      flatten(*it, key, out);
    } else if (it->is_number()) {
      out->push_back({key, it->get<double>()});
    } else if (it->is_boolean()) {
      out->push_back({key, it->get<bool>() ? 1.0 : 0.0});
    }
  }
}

void keep_latest(ScalarSeries* s) {
  const std::vector<size_t> keep = latest_indices(s->x);
  if (keep.size() == s->x.size()) return;
  s->x = pick(s->x, keep);
  s->y = pick(s->y, keep);
}

RoleScalars read_role(const std::string& role, const std::string& dir,
                      std::vector<std::string>* notes) {
  RoleScalars r;
  r.role = role;
  std::map<std::string, size_t> index;
  for (const std::string& file : list_event_files(dir)) {
    require_inside(dir, file);
    r.files.push_back(file);
    const EventFileContents c = read_event_file(file);
    if (c.status != tfrecord::ScanStatus::kComplete) {
      notes->push_back(c.problem + " (" + std::to_string(c.scalars.size()) +
                       " scalars before it kept)");
    }
    for (const ScalarPoint& p : c.scalars) {
      auto [it, added] = index.try_emplace(p.tag, r.series.size());
      if (added) r.series.push_back({p.tag, {}, {}});
      ScalarSeries& s = r.series[it->second];
      s.x.push_back(static_cast<double>(p.step));
      s.y.push_back(static_cast<double>(p.value));
    }
  }
  for (ScalarSeries& s : r.series) keep_latest(&s);
  return r;
}

bool is_file(const std::string& path) { return fs::is_regular_file(path); }

}  // namespace

int MetricsTable::column_of(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

int StatusLog::field_of(const std::string& name) const {
  const auto it = std::find(fields.begin(), fields.end(), name);
  return it == fields.end() ? -1 : static_cast<int>(it - fields.begin());
}

std::vector<size_t> latest_indices(const std::vector<double>& x) {
  std::vector<size_t> keep;
  double limit = std::numeric_limits<double>::infinity();
  for (size_t i = x.size(); i-- > 0;) {
    if (x[i] < limit) {
      keep.push_back(i);
      limit = x[i];
    }
  }
  std::reverse(keep.begin(), keep.end());
  return keep;
}

MetricsTable read_metrics_csv(const std::string& path, std::vector<std::string>* notes) {
  MetricsTable t;
  t.path = path;
  bool unterminated = false;
  std::vector<std::string> lines = split_lines(read_file(path), &unterminated);
  if (lines.empty()) throw std::runtime_error(path + ": empty (no header line)");
  t.columns = split_cells(lines[0]);
  if (t.columns.empty() || t.columns[0] != "episode") {
    // The content is not quoted: the file may be anything a link pointed to.
    throw std::runtime_error(where(path, 1) +
                             ": not a metrics.csv header (its first cell is "
                             "not 'episode')");
  }
  std::vector<std::string> texts;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    const bool last_partial = unterminated && i + 1 == lines.size();
    const std::vector<std::string> cells = split_cells(lines[i]);
    std::vector<double> row;
    std::string problem;
    if (cells.size() != t.columns.size()) {
      problem = std::to_string(cells.size()) + " cells, the header has " +
                std::to_string(t.columns.size());
    }
    for (size_t c = 0; problem.empty() && c < cells.size(); ++c) {
      const std::optional<double> v = parse_number(cells[c]);
      if (!v) {
        problem = "column " + t.columns[c] + " is not a number";  // the cell is not quoted
      } else {
        row.push_back(*v);
      }
    }
    if (!problem.empty()) {
      if (last_partial) {
        notes->push_back(where(path, i + 1) + ": incomplete last line skipped (" + problem + ")");
        break;
      }
      throw std::runtime_error(where(path, i + 1) + ": " + problem);
    }
    t.rows.push_back(std::move(row));
    texts.push_back(lines[i]);
  }
  std::vector<double> episodes;
  for (const auto& row : t.rows) episodes.push_back(row[0]);
  const std::vector<size_t> keep = latest_indices(episodes);
  if (keep.size() != t.rows.size()) {
    notes->push_back(path + ": " + std::to_string(t.rows.size() - keep.size()) +
                     " rows logged again by a resumed run: the later ones kept");
    t.rows = pick(t.rows, keep);
    texts = pick(texts, keep);
  }
  if (!texts.empty()) t.last_row_text = split_cells(texts.back());
  return t;
}

StatusLog read_status_jsonl(const std::string& path, std::vector<std::string>* notes) {
  StatusLog log;
  log.path = path;
  bool unterminated = false;
  const std::vector<std::string> lines = split_lines(read_file(path), &unterminated);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    nlohmann::json j = nlohmann::json::parse(lines[i], nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      if (unterminated && i + 1 == lines.size()) {
        notes->push_back(where(path, i + 1) + ": incomplete last line skipped");
        break;
      }
      throw std::runtime_error(where(path, i + 1) + ": not a JSON object");
    }
    std::vector<std::pair<std::string, double>> values;
    flatten(j, "", &values);
    std::vector<double> row(log.fields.size(), kMissing);
    for (const auto& [key, v] : values) {
      int f = log.field_of(key);
      if (f < 0) {
        f = static_cast<int>(log.fields.size());
        log.fields.push_back(key);
        for (auto& earlier : log.rows) earlier.push_back(kMissing);
        row.push_back(kMissing);
      }
      row[static_cast<size_t>(f)] = v;
    }
    log.rows.push_back(std::move(row));
  }
  return log;
}

EvalFile read_eval_json(const std::string& path) {
  const std::string text = read_file(path);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    throw std::runtime_error(path +
                             ": not one JSON object (the last line of `cimarl eval --json`)");
  }
  EvalFile e;
  e.path = path;
  for (auto it = j.begin(); it != j.end(); ++it) {
    e.fields.emplace_back(it.key(), it->is_string() ? it->get<std::string>() : it->dump());
  }
  return e;
}

std::vector<RoleScalars> read_tensorboard(const std::string& tb_dir,
                                          std::vector<std::string>* notes) {
  std::vector<std::string> roles;
  for (const auto& entry : fs::directory_iterator(tb_dir)) {
    if (entry.is_directory()) roles.push_back(entry.path().filename().string());
  }
  std::sort(roles.begin(), roles.end());
  std::vector<RoleScalars> out;
  for (const std::string& role : roles) {
    require_inside(tb_dir, tb_dir + "/" + role);
    RoleScalars r = read_role(role, tb_dir + "/" + role, notes);
    if (!r.files.empty()) out.push_back(std::move(r));
  }
  return out;
}

RunData load_run(const std::string& dir_in) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!fs::is_directory(dir)) {
    throw std::invalid_argument(dir + ": " +
                                (fs::exists(dir) ? "not a directory" : "no such directory"));
  }
  const bool any = is_file(dir + "/config.pbtxt") || is_file(dir + "/metrics.csv") ||
                   is_file(dir + "/status.jsonl") || fs::is_directory(dir + "/tb") ||
                   fs::is_directory(dir + "/checkpoints");
  if (!any) {
    throw std::invalid_argument(dir +
                                ": not a run directory (none of config.pbtxt, metrics.csv, "
                                "status.jsonl, tb/, checkpoints/ is in it)");
  }
  // Every file read is inside the run: a link planted there to a file elsewhere (a key) is
  // refused, never embedded in the page.
  for (const char* name :
       {"config.pbtxt", "metrics.csv", "status.jsonl", "eval.json", "tb", "checkpoints"}) {
    const std::string path = dir + "/" + name;
    if (fs::exists(fs::symlink_status(path))) require_inside(dir, path);
  }
  const std::string sibling_eval = dir + ".eval.json";  // written by `cimarl experiment`
  if (fs::is_symlink(sibling_eval)) {
    throw std::runtime_error(sibling_eval + ": a symbolic link; refused");
  }
  RunData run;
  run.dir = dir;
  if (is_file(dir + "/config.pbtxt")) {
    run.config_path = dir + "/config.pbtxt";
    run.config_text = read_file(run.config_path);
  }
  if (is_file(dir + "/metrics.csv")) {
    run.metrics = read_metrics_csv(dir + "/metrics.csv", &run.notes);
  }
  if (fs::is_directory(dir + "/tb")) run.tensorboard = read_tensorboard(dir + "/tb", &run.notes);
  if (is_file(dir + "/status.jsonl")) {
    run.status = read_status_jsonl(dir + "/status.jsonl", &run.notes);
  }
  for (const std::string& path : {dir + ".eval.json", dir + "/eval.json"}) {
    if (is_file(path)) run.evals.push_back(read_eval_json(path));
  }
  if (fs::is_directory(dir + "/checkpoints")) {
    for (const std::string& path : list_checkpoints(dir)) {
      run.checkpoints.push_back(fs::path(path).filename().string());
    }
  }
  return run;
}

}  // namespace cimarl::report
