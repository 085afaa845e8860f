#include "learner/metrics_csv.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace cimarl {
namespace {

void append_number(std::string* row, const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  *row += buf;
}

}  // namespace

MetricsCsv::MetricsCsv(const std::string& path, const std::vector<std::string>& episode_metrics,
                       const std::vector<Metric>& columns)
    : path_(path), n_episode_metrics_(episode_metrics.size()) {
  // Never through a link planted at the name (O_NOFOLLOW); a resumed run appends.
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path + ": cannot open for appending: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(path + ": not a regular file");
  }
  if (st.st_size == 0) {
    std::string header = "episode,env_steps,updates,wall_s,return";
    for (const auto& name : episode_metrics) header += "," + name;
    for (const auto& m : columns) header += "," + m.name;
    append_line(header + "\n");
  }
}

MetricsCsv::~MetricsCsv() {
  if (fd_ >= 0) ::close(fd_);
}

void MetricsCsv::append_line(const std::string& line) {
  const off_t before = ::lseek(fd_, 0, SEEK_END);
  size_t off = 0;
  while (off < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + off, line.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "no progress";
      // Take back the part of the row that was written: the file never ends in a torn row.
      if (before >= 0 && ::ftruncate(fd_, before) != 0) {
        throw std::runtime_error(path_ + ": write failed (" + why +
                                 "); the partial row could not be removed either");
      }
      throw std::runtime_error(path_ + ": write failed: " + why);
    }
    off += static_cast<size_t>(n);
  }
}

void MetricsCsv::write(const EpisodeSummary& s, const std::vector<Metric>& metrics) {
  if (s.metrics.size() != n_episode_metrics_) {
    throw std::invalid_argument(path_ + ": a row with " + std::to_string(s.metrics.size()) +
                                " episode metrics, the header has " +
                                std::to_string(n_episode_metrics_));
  }
  std::string row = std::to_string(s.episodes) + "," + std::to_string(s.env_steps) + "," +
                    std::to_string(s.updates) + ",";
  append_number(&row, "%.3f", s.wall_s);
  append_number(&row, ",%.6g", s.episode_return);
  for (const double v : s.metrics) append_number(&row, ",%.6g", v);
  for (const auto& m : metrics) append_number(&row, ",%.6g", m.value);
  append_line(row + "\n");
}

}  // namespace cimarl
