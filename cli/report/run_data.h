// What a run directory holds, read for `cimarl report`: config.pbtxt, metrics.csv (one row
// per logging period), tb/<role>/ event files, status.jsonl (launch's counters, one object
// a second), evaluation JSON (<dir>.eval.json of `cimarl experiment`, <dir>/eval.json) and
// the checkpoints. Loading only: nothing here knows HTML.
//
// Rows written twice (a run resumed from an earlier checkpoint appends rows whose episode or
// step goes back) keep the later ones, as the experiment's curves do.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cimarl::report {

// metrics.csv: values by column, and the last row's cells as written (the page shows them).
struct MetricsTable {
  std::string path;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;         // [row][column]
  std::vector<std::string> last_row_text;        // empty without rows
  int column_of(const std::string& name) const;  // -1 when absent
};

// One TensorBoard tag of one role: x = the event step (env steps), y = the value.
struct ScalarSeries {
  std::string tag;
  std::vector<double> x, y;
};

struct RoleScalars {
  std::string role;  // tb/<role>
  std::vector<std::string> files;
  std::vector<ScalarSeries> series;  // in the order tags first appear
};

// status.jsonl, numbers flattened: nested objects as "policy_lag.p50"; arrays and the
// process ids (pids) left out. NaN where a line lacks a field.
struct StatusLog {
  std::string path;
  std::vector<std::string> fields;              // in the order first seen
  std::vector<std::vector<double>> rows;        // [line][field]
  int field_of(const std::string& name) const;  // -1 when absent
};

// An evaluation JSON object: its keys and values as JSON text, in file order.
struct EvalFile {
  std::string path;
  std::vector<std::pair<std::string, std::string>> fields;
};

struct RunData {
  std::string dir;
  std::string config_path, config_text;  // empty without config.pbtxt
  std::optional<MetricsTable> metrics;
  std::vector<RoleScalars> tensorboard;  // by role name
  std::optional<StatusLog> status;
  std::vector<EvalFile> evals;
  std::vector<std::string> checkpoints;  // file names, oldest first
  std::vector<std::string> notes;        // damage tolerated while reading (shown on the page)
};

// Each throws std::runtime_error "<file>: line N[, column C]: ..." on malformed content.
// A last line without its newline (a process killed while writing) is skipped, with a
// note in `notes`.
MetricsTable read_metrics_csv(const std::string& path, std::vector<std::string>* notes);
StatusLog read_status_jsonl(const std::string& path, std::vector<std::string>* notes);
EvalFile read_eval_json(const std::string& path);
// Every event file of <tb_dir>/<role>/; a truncated or corrupt file keeps what precedes
// the damage and adds a note.
std::vector<RoleScalars> read_tensorboard(const std::string& tb_dir,
                                          std::vector<std::string>* notes);

// Reads whatever of the above `dir` holds. Throws std::invalid_argument naming `dir` when it
// is not a directory or holds none of config.pbtxt, metrics.csv, status.jsonl, tb/,
// checkpoints/.
RunData load_run(const std::string& dir);

// The indices to keep of points at x: every point whose x is not below all later x
// (x[i] >= x[j] for some j > i) is dropped, so a resumed run's repeated rows keep their
// later values. In order, x increasing.
std::vector<size_t> latest_indices(const std::vector<double>& x);

}  // namespace cimarl::report
