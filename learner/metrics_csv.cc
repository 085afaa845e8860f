#include "learner/metrics_csv.h"

#include <filesystem>
#include <stdexcept>

namespace cimarl {

MetricsCsv::MetricsCsv(const std::string& path, const std::vector<std::string>& episode_metrics,
                       const std::vector<Metric>& columns)
    : path_(path), n_episode_metrics_(episode_metrics.size()) {
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) throw std::runtime_error(path + ": cannot open for appending");
  if (fresh) {
    std::fprintf(file_, "episode,env_steps,updates,wall_s,return");
    for (const auto& name : episode_metrics) std::fprintf(file_, ",%s", name.c_str());
    for (const auto& m : columns) std::fprintf(file_, ",%s", m.name.c_str());
    std::fprintf(file_, "\n");
    std::fflush(file_);
  }
}

MetricsCsv::~MetricsCsv() {
  if (file_ != nullptr) std::fclose(file_);
}

void MetricsCsv::write(const EpisodeSummary& s, const std::vector<Metric>& metrics) {
  if (s.metrics.size() != n_episode_metrics_) {
    throw std::invalid_argument(path_ + ": a row with " + std::to_string(s.metrics.size()) +
                                " episode metrics, the header has " +
                                std::to_string(n_episode_metrics_));
  }
  std::fprintf(file_, "%lld,%lld,%lld,%.3f,%.6g", static_cast<long long>(s.episodes),
               static_cast<long long>(s.env_steps), static_cast<long long>(s.updates), s.wall_s,
               s.episode_return);
  for (const double v : s.metrics) std::fprintf(file_, ",%.6g", v);
  for (const auto& m : metrics) std::fprintf(file_, ",%.6g", m.value);
  std::fprintf(file_, "\n");
  std::fflush(file_);
}

}  // namespace cimarl
