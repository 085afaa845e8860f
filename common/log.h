// Logging goes through spdlog; this header sets the project's format and level once, keeps
// repeated lines from flooding a log (a count per interval instead of a line per event), and
// rotates a log that stderr writes into a file once it passes a size (--log-max-mb).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

namespace cimarl {

// Sets the pattern and level ("trace".."off"); an unknown level name throws. The default
// logger writes to stderr through a LogRateLimiter keyed by the line with its digits removed
// (so "drop from pid 12" and "drop from pid 13" are one kind of line).
void init_logging(const std::string& level = "info");

// Lets `burst` lines of each key through per `interval_s`; what it holds back is counted and
// reported by one line when the key's interval has ended. Not thread-safe: callers lock.
class LogRateLimiter {
 public:
  static constexpr int kDefaultBurst = 20;
  static constexpr double kDefaultIntervalS = 10;

  explicit LogRateLimiter(int burst = kDefaultBurst, double interval_s = kDefaultIntervalS)
      : burst_(burst), interval_s_(interval_s) {}

  // True if the line of `key` is to be written now. `sample` (the line, shortened) is kept
  // for the summary. Summaries of intervals that ended by `now_s` are appended to `summaries`.
  bool admit(const std::string& key, const std::string& sample, double now_s,
             std::vector<std::string>* summaries);
  // Appends the summaries of every interval that ended by `now_s`.
  void flush(double now_s, std::vector<std::string>* summaries);
  uint64_t suppressed() const { return suppressed_total_; }

 private:
  struct Window {
    double start_s = 0;
    int written = 0;
    uint64_t held = 0;
    std::string sample;
  };
  void close_if_ended(Window& w, double now_s, std::vector<std::string>* summaries);

  int burst_;
  double interval_s_;
  std::map<std::string, Window> windows_;
  uint64_t suppressed_total_ = 0;
};

// The line with runs of digits replaced by '#': the key of "the same line again".
std::string log_line_key(const std::string& line);

// Size limit of this process's log: when stderr is a regular file larger than `max_bytes`,
// rotate_log_if_needed() renames it to <file>.1 (replacing an older one) and sends stdout (if
// it wrote to the same file) and stderr to a new <file>. 0 (the default): never.
void set_log_max_bytes(uint64_t max_bytes);
uint64_t log_max_bytes();
// Called after writing log lines (the default logger and Cyclone's sink do); thread-safe.
void rotate_log_if_needed();

}  // namespace cimarl
