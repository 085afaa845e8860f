// Shared by the dds tests: a domain id per test (150..200) and a run id per process, so that
// parallel test processes never see each other's data.
#pragma once

#include <unistd.h>

#include <string>

#include "common/dds/participant.h"

namespace cimarl::dds::testing {

// Each test passes its own offset (0..50).
inline int test_domain(int offset) { return 150 + offset; }

inline std::string test_run_id() { return "dds-test-" + std::to_string(::getpid()); }

inline ParticipantOptions loopback_options(int domain_id) {
  ParticipantOptions options;
  options.domain_id = domain_id;
  return options;
}

}  // namespace cimarl::dds::testing
