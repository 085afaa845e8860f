// The run directory's metrics.csv, shared by `cimarl train` and the learner role: one
// header (written only when the file is new, so resumed runs append), then one row per
// logging period with the episode summaries and the algorithm's metrics.
#pragma once

#include <cstdint>
#include <cstdio>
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
  double coverage = 0;
  double distance = 0;
};

class MetricsCsv {
 public:
  // Opens `path` for appending; throws std::runtime_error naming it on failure.
  MetricsCsv(const std::string& path, const std::vector<Metric>& columns);
  ~MetricsCsv();
  MetricsCsv(const MetricsCsv&) = delete;
  MetricsCsv& operator=(const MetricsCsv&) = delete;

  // Appends one row and flushes it, so a killed process loses no written row.
  void write(const EpisodeSummary& s, const std::vector<Metric>& metrics);

 private:
  std::FILE* file_ = nullptr;
};

}  // namespace cimarl
