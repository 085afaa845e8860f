// Cyclone's own log lines (warnings, errors, info: e.g. one "malformed packet received" per
// bad datagram) through one sink of this process: repeated lines are held back per call site
// (common/log.h, LogRateLimiter: a count per interval instead of a line per packet) before
// they reach stderr, the log is rotated at --log-max-mb, and the lines by which Cyclone's
// security reports a refused peer are counted (Status.security_*; Cyclone 0.10.2 offers no
// listener or status for either, docs/dds.md).
#pragma once

#include <cstdint>
#include <string>

namespace cimarl::dds {

struct DdsLogCounts {
  // Authentication refused a peer: "Validate remote identity failed", "Begin handshake
  // reply/request failed" (e.g. a certificate of another CA), "Process handshake failed", a
  // bad handshake token, ...
  uint64_t handshakes_refused = 0;
  // Access control refused a peer or one of its endpoints: "Plugin does not allow remote
  // participant", "Access control does not allow remote writer/reader/topic", "Non secure
  // remote writer/reader ... is not allowed", an endpoint's "security_attributes mismatch"
  // (a member under a weaker governance), ...
  uint64_t permissions_refused = 0;
  uint64_t lines = 0;       // every line Cyclone logged
  uint64_t suppressed = 0;  // held back by the rate limit
};

// Installs the sink (once per process; Domain::open calls it before creating a domain).
void install_dds_log_sink();
// What the sink has seen so far in this process.
DdsLogCounts dds_log_counts();
// Writes the summaries of rate-limit intervals that have ended (StatusPublisher calls it on
// every status, so a flood that stopped is still reported).
void flush_dds_log();

// Which counter a Cyclone log line falls into (exposed for tests): 1 handshake, 2 permission,
// 0 neither.
int classify_dds_log_line(const std::string& message);

}  // namespace cimarl::dds
