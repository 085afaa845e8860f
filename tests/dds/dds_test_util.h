// Shared by the dds tests: a domain id per test (claimed for this process, see
// tests/support/test_domains.h) and a run id per process, so that parallel test processes
// never see each other's data.
#pragma once

#include <unistd.h>

#include <string>

#include "common/dds/participant.h"
#include "tests/support/test_domains.h"

namespace cimarl::dds::testing {

// Each test passes its own key; the same key gives the same domain within a process.
inline int test_domain(int key) { return test_support::test_domain(key); }

inline std::string test_run_id() { return "dds-test-" + std::to_string(::getpid()); }

inline ParticipantOptions loopback_options(int domain_id) {
  ParticipantOptions options;
  options.domain_id = domain_id;
  return options;
}

}  // namespace cimarl::dds::testing
