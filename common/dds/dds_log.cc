#include "common/dds/dds_log.h"

#include <dds/ddsrt/log.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <vector>

#include "common/log.h"

namespace cimarl::dds {
namespace {

double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct SinkState {
  std::mutex mutex;
  LogRateLimiter limiter;
  DdsLogCounts counts;
};

SinkState& state() {
  static SinkState* s = new SinkState();  // never destroyed: Cyclone may log at exit
  return *s;
}

void write_summaries(const std::vector<std::string>& summaries) {
  for (const std::string& s : summaries) std::fprintf(stderr, "[cyclone] %s\n", s.c_str());
}

// Called by Cyclone for every log line (any thread), under its own sink lock.
void sink(void* /*arg*/, const dds_log_data_t* data) {
  SinkState& s = state();
  const std::string message(data->message, data->size);
  std::vector<std::string> summaries;
  bool write = false;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    ++s.counts.lines;
    const int kind = classify_dds_log_line(message);
    if (kind == 1) ++s.counts.handshakes_refused;
    if (kind == 2) ++s.counts.permissions_refused;
    // One kind of line per call site in Cyclone's source: a packet's bytes do not make it new.
    const std::string key =
        std::string(data->file != nullptr ? data->file : "?") + ":" + std::to_string(data->line);
    write = s.limiter.admit(key, message, steady_seconds(), &summaries);
    if (!write) ++s.counts.suppressed;
    write_summaries(summaries);
    if (write) {
      std::fwrite(data->message - data->hdrsize, 1, data->hdrsize + data->size, stderr);
      std::fputc('\n', stderr);
    }
    if (write || !summaries.empty()) std::fflush(stderr);
  }
  if (write || !summaries.empty()) rotate_log_if_needed();
}

}  // namespace

int classify_dds_log_line(const std::string& m) {
  static const char* const kHandshake[] = {
      "alidate remote identity failed",  // "Validate ..." and "validate ..."
      "Begin handshake reply failed",   "Begin handshake request failed",
      "Process handshake failed",       "Getting shared secret failed",
      "handshake message token",
      // Not "Remote secure participant ... not allowed": healthy secure runs log it at start.
  };
  static const char* const kPermission[] = {
      "does not allow remote",
      "Could not get remote participant",
      "authenticate_peer_credential_token",
      "is not allowed.",
      "security_attributes mismatch",  // an endpoint whose protection our governance refuses
  };
  for (const char* p : kHandshake) {
    if (m.find(p) != std::string::npos) return 1;
  }
  for (const char* p : kPermission) {
    if (m.find(p) != std::string::npos) return 2;
  }
  return 0;
}

void install_dds_log_sink() {
  static std::once_flag once;
  std::call_once(once, [] { dds_set_log_sink(&sink, nullptr); });
}

DdsLogCounts dds_log_counts() {
  SinkState& s = state();
  const std::lock_guard<std::mutex> lock(s.mutex);
  return s.counts;
}

void flush_dds_log() {
  SinkState& s = state();
  std::vector<std::string> summaries;
  {
    const std::lock_guard<std::mutex> lock(s.mutex);
    s.limiter.flush(steady_seconds(), &summaries);
    write_summaries(summaries);
    if (!summaries.empty()) std::fflush(stderr);
  }
  if (!summaries.empty()) rotate_log_if_needed();
}

}  // namespace cimarl::dds
