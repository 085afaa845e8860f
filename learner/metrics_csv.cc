#include "learner/metrics_csv.h"

#include <filesystem>
#include <stdexcept>

namespace cimarl {

MetricsCsv::MetricsCsv(const std::string& path, const std::vector<Metric>& columns) {
  const bool fresh = !std::filesystem::exists(path) || std::filesystem::file_size(path) == 0;
  file_ = std::fopen(path.c_str(), "a");
  if (file_ == nullptr) throw std::runtime_error(path + ": cannot open for appending");
  if (fresh) {
    std::fprintf(file_, "episode,env_steps,updates,wall_s,return,coverage,distance");
    for (const auto& m : columns) std::fprintf(file_, ",%s", m.name.c_str());
    std::fprintf(file_, "\n");
    std::fflush(file_);
  }
}

MetricsCsv::~MetricsCsv() {
  if (file_ != nullptr) std::fclose(file_);
}

void MetricsCsv::write(const EpisodeSummary& s, const std::vector<Metric>& metrics) {
  std::fprintf(file_, "%lld,%lld,%lld,%.3f,%.6g,%.6g,%.6g", static_cast<long long>(s.episodes),
               static_cast<long long>(s.env_steps), static_cast<long long>(s.updates), s.wall_s,
               s.episode_return, s.coverage, s.distance);
  for (const auto& m : metrics) std::fprintf(file_, ",%.6g", m.value);
  std::fprintf(file_, "\n");
  std::fflush(file_);
}

}  // namespace cimarl
