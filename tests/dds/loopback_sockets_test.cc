// Under the built-in loopback configuration every UDP socket a domain opens is bound to the
// device lo (Cyclone 0.10.2 binds its receive sockets to 0.0.0.0 whatever it is told); a
// configuration the user gives is left as it is. Cyclone's log lines are classified and
// counted (security refusals); repeated lines are held back by the rate limiter.
#include "common/dds/loopback_sockets.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/dds/dds_config.h"
#include "common/dds/dds_log.h"
#include "common/dds/participant.h"
#include "common/log.h"
#include "dds_test_util.h"

namespace cimarl::dds {
namespace {

using testing::test_domain;

std::set<std::pair<int, uint64_t>> new_sockets(const std::set<std::pair<int, uint64_t>>& before) {
  std::set<std::pair<int, uint64_t>> out;
  for (const auto& s : udp_sockets()) {
    if (before.count(s) == 0) out.insert(s);
  }
  return out;
}

TEST(LoopbackSockets, BuiltInConfigurationBindsEveryNewUdpSocketToLo) {
  const auto before = udp_sockets();
  ParticipantOptions options;
  options.domain_id = test_domain(30);
  options.max_participants = 8;
  Participant participant(options);
  ASSERT_TRUE(participant.domain().config().loopback_only);
  const auto created = new_sockets(before);
  ASSERT_GE(created.size(), 2u);  // Cyclone's unicast discovery and data sockets, at least
  EXPECT_EQ(participant.domain().loopback_sockets(), static_cast<int>(created.size()));
  for (const auto& [fd, inode] : created) EXPECT_EQ(bound_device(fd), "lo") << "fd " << fd;
}

TEST(LoopbackSockets, AUserConfigurationIsLeftAsItIs) {
  MultiHostConfig config;
  config.interface_name = "lo";
  config.peers = {"127.0.0.1"};
  config.max_participants = 8;
  const auto before = udp_sockets();
  Participant participant(
      Domain::open(test_domain(31), {multihost_config_xml(config), "a user's file"}));
  EXPECT_FALSE(participant.domain().config().loopback_only);
  EXPECT_EQ(participant.domain().loopback_sockets(), 0);
  const auto created = new_sockets(before);
  ASSERT_GE(created.size(), 2u);
  for (const auto& [fd, inode] : created) EXPECT_EQ(bound_device(fd), "") << "fd " << fd;
}

TEST(DdsLog, SecurityRefusalsAreClassifiedFromCyclonesLines) {
  EXPECT_EQ(classify_dds_log_line("Begin handshake reply failed: Certificate not valid: error: "
                                  "certificate signature failure; subject: /O=cimarl/CN=x"),
            1);
  EXPECT_EQ(classify_dds_log_line("Validate remote identity failed: ..."), 1);
  EXPECT_EQ(classify_dds_log_line("validate remote identity failed: remote participant (1:2:3:4) "
                                  "identity token missing"),
            1);
  EXPECT_EQ(classify_dds_log_line("Access control does not allow remote writer 1:2:3:4"), 2);
  EXPECT_EQ(classify_dds_log_line("Non secure remote reader 1:2:3:4 is not allowed."), 2);
  EXPECT_EQ(classify_dds_log_line("match_remote_writer 1:2:3:702 with reader 4:5:6:607 "
                                  "security_attributes mismatch: 0x80000000.0x80000000 - ..."),
            2);
  // Logged by healthy secure runs at start: not a refusal.
  EXPECT_EQ(classify_dds_log_line("Remote secure participant 1:2:3:1c1 not allowed"), 0);
  EXPECT_EQ(classify_dds_log_line("malformed packet received from vendor 1.16 state parse:DATA"),
            0);
}

TEST(LogRateLimiter, LetsABurstThroughPerIntervalAndCountsTheRest) {
  LogRateLimiter limiter(3, 10.0);
  std::vector<std::string> summaries;
  int written = 0;
  for (int k = 0; k < 100; ++k) written += limiter.admit("a", "line a", 0.001 * k, &summaries);
  EXPECT_EQ(written, 3);
  EXPECT_TRUE(limiter.admit("b", "line b", 0.2, &summaries));  // another key, its own budget
  EXPECT_TRUE(summaries.empty());
  EXPECT_EQ(limiter.suppressed(), 97u);
  limiter.flush(10.5, &summaries);  // a's interval ended
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_EQ(summaries[0], "97 more log lines like this one in 10 s, not written: line a");
  EXPECT_TRUE(limiter.admit("a", "line a", 10.6, &summaries));  // a new interval
  EXPECT_EQ(log_line_key("drop from pid 12 at 3.5 s"), "drop from pid # at #.# s");
  EXPECT_EQ(log_line_key("drop from pid 13 at 4.25 s"), log_line_key("drop from pid 12 at 3.5 s"));
}

}  // namespace
}  // namespace cimarl::dds
