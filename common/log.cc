#include "common/log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <stdexcept>

#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

namespace cimarl {
namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// stderr with repeated lines held back (LogRateLimiter), then the size check.
class RateLimitedSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  RateLimitedSink() : inner_(std::make_shared<spdlog::sinks::stderr_color_sink_st>()) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const std::string text(msg.payload.data(), msg.payload.size());
    std::vector<std::string> summaries;
    const bool write = limiter_.admit(log_line_key(text), text, steady_seconds(), &summaries);
    for (const std::string& s : summaries) {
      spdlog::details::log_msg note(msg.logger_name, spdlog::level::warn, s);
      inner_->log(note);
    }
    if (write) inner_->log(msg);
    if (write || !summaries.empty()) {
      inner_->flush();
      rotate_log_if_needed();
    }
  }
  void flush_() override { inner_->flush(); }
  void set_pattern_(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter_(std::unique_ptr<spdlog::formatter> f) override {
    inner_->set_formatter(std::move(f));
  }

 private:
  std::shared_ptr<spdlog::sinks::stderr_color_sink_st> inner_;
  LogRateLimiter limiter_;
};

std::atomic<uint64_t> g_log_max_bytes{0};

}  // namespace

void init_logging(const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw std::invalid_argument("--log-level '" + level +
                                "': expected trace, debug, info, warn, error or off");
  }
  spdlog::set_default_logger(
      std::make_shared<spdlog::logger>("", std::make_shared<RateLimitedSink>()));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::set_level(lvl);
}

std::string log_line_key(const std::string& line) {
  std::string key;
  key.reserve(line.size());
  for (const char c : line) {
    const bool digit = std::isdigit(static_cast<unsigned char>(c)) != 0;
    if (!digit) {
      key += c;
    } else if (key.empty() || key.back() != '#') {
      key += '#';
    }
  }
  return key;
}

void LogRateLimiter::close_if_ended(Window& w, double now_s, std::vector<std::string>* summaries) {
  if (now_s - w.start_s < interval_s_) return;
  if (w.held > 0) {
    char head[96];
    std::snprintf(head, sizeof(head), "%llu more log lines like this one in %.0f s, not written: ",
                  static_cast<unsigned long long>(w.held), interval_s_);
    summaries->push_back(head + w.sample);
  }
  w = Window{now_s, 0, 0, {}};
}

bool LogRateLimiter::admit(const std::string& key, const std::string& sample, double now_s,
                           std::vector<std::string>* summaries) {
  flush(now_s, summaries);
  auto [it, added] = windows_.try_emplace(key);
  Window& w = it->second;
  if (added) w.start_s = now_s;
  if (w.written < burst_) {
    ++w.written;
    return true;
  }
  ++w.held;
  ++suppressed_total_;
  if (w.held == 1) w.sample = sample.substr(0, 160);
  return false;
}

void LogRateLimiter::flush(double now_s, std::vector<std::string>* summaries) {
  for (auto it = windows_.begin(); it != windows_.end();) {
    close_if_ended(it->second, now_s, summaries);
    // A key quiet for a whole interval is forgotten: the table stays as small as the traffic.
    if (it->second.written == 0 && it->second.held == 0) {
      it = windows_.erase(it);
    } else {
      ++it;
    }
  }
}

void set_log_max_bytes(uint64_t max_bytes) { g_log_max_bytes.store(max_bytes); }
uint64_t log_max_bytes() { return g_log_max_bytes.load(); }

void rotate_log_if_needed() {
  const uint64_t limit = g_log_max_bytes.load(std::memory_order_relaxed);
  if (limit == 0) return;
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  struct stat err {};
  if (fstat(STDERR_FILENO, &err) != 0 || !S_ISREG(err.st_mode) ||
      static_cast<uint64_t>(err.st_size) <= limit) {
    return;
  }
  char buf[4096];
  const ssize_t n = readlink("/proc/self/fd/2", buf, sizeof(buf) - 1);
  if (n <= 0) return;
  const std::string path(buf, static_cast<size_t>(n));
  struct stat named {};
  // Only if the name still is this file (not already rotated by another process).
  if (stat(path.c_str(), &named) != 0 || named.st_ino != err.st_ino) return;
  if (std::rename(path.c_str(), (path + ".1").c_str()) != 0) return;
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, err.st_mode & 0777);
  if (fd < 0) return;
  struct stat out {};
  std::fflush(stdout);
  std::fflush(stderr);
  if (fstat(STDOUT_FILENO, &out) == 0 && out.st_ino == err.st_ino && out.st_dev == err.st_dev) {
    dup2(fd, STDOUT_FILENO);
  }
  dup2(fd, STDERR_FILENO);
  close(fd);
}

}  // namespace cimarl
