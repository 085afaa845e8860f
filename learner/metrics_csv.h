// The run directory's metrics.csv, shared by `cimarl train` and the learner role: one
// header (written only when the file is new, so resumed runs append), then one row per
// logging period with the episode summaries and the algorithm's metrics. The episode
// columns are named by the scenario: episode,env_steps,updates,wall_s,return, then its
// metric names (coverage,distance for the particle tasks), then the algorithm's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "learner/algorithm.h"

namespace cimarl {

struct EpisodeSummary {
  int64_t episodes = 0;
  int64_t env_steps = 0;
  int64_t updates = 0;
  double wall_s = 0;
  double episode_return = 0;
  std::vector<double> metrics;  // means of the scenario's metrics, in MetricsCsv's order
};

class MetricsCsv {
 public:
  // Opens `path` for appending (never through a symbolic link); throws std::runtime_error
  // naming it on failure.
  // `episode_metrics`: the scenario's metric names; `columns`: the algorithm's metrics.
  MetricsCsv(const std::string& path, const std::vector<std::string>& episode_metrics,
             const std::vector<Metric>& columns);
  ~MetricsCsv();
  MetricsCsv(const MetricsCsv&) = delete;
  MetricsCsv& operator=(const MetricsCsv&) = delete;

  // Appends one row in one write(2), unbuffered, so a killed process loses no written row.
  // Throws std::invalid_argument when s.metrics does not hold one value per episode metric,
  // std::runtime_error naming the file when the write fails (disk full, file size limit):
  // the part of the row written is taken back first, so the file never ends in a torn row.
  void write(const EpisodeSummary& s, const std::vector<Metric>& metrics);

 private:
  void append_line(const std::string& line);

  std::string path_;
  size_t n_episode_metrics_ = 0;
  int fd_ = -1;
};

}  // namespace cimarl
