// Configurations: the built-in loopback one, refusals with clear messages, and the
// multi-host one written by `cimarl dds-config`.
#include "common/dds/dds_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/dds/error.h"
#include "common/dds/participant.h"
#include "common/files.h"
#include "dds_test_util.h"

namespace cimarl::dds {
namespace {

using ::testing::HasSubstr;
using testing::test_domain;

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "-" + std::to_string(::getpid());
}

std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

TEST(DdsConfig, LoopbackConfigNamesLoopbackOnly) {
  const std::string xml = loopback_config_xml(32);
  EXPECT_THAT(xml, HasSubstr("<NetworkInterface name=\"lo\"/>"));
  EXPECT_THAT(xml, HasSubstr("<AllowMulticast>false</AllowMulticast>"));
  EXPECT_THAT(xml, HasSubstr("<Peer address=\"127.0.0.1\"/>"));
  EXPECT_THAT(xml, HasSubstr("<ParticipantIndex>auto</ParticipantIndex>"));
  EXPECT_THAT(xml, HasSubstr("<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"));
}

TEST(DdsConfig, LoopbackConfigAcceptedAndParticipantCreated) {
  const int domain_id = test_domain(0);
  const EffectiveDdsConfig config = resolve_dds_config("", "", domain_id);
  EXPECT_EQ(config.source, "built-in loopback configuration");
  Participant participant(Domain::open(domain_id, config));
  EXPECT_GT(participant.handle(), 0);
  EXPECT_EQ(participant.domain().id(), domain_id);
}

TEST(DdsConfig, TwoParticipantsShareTheDomainOfTheProcess) {
  const int domain_id = test_domain(1);
  Participant first(testing::loopback_options(domain_id));
  Participant second(testing::loopback_options(domain_id));
  EXPECT_EQ(&first.domain(), &second.domain());
}

TEST(DdsConfig, DomainOpenWithOtherConfigRefused) {
  const int domain_id = test_domain(2);
  auto domain = Domain::open(domain_id, {loopback_config_xml(32), "built-in loopback"});
  try {
    Domain::open(domain_id, {loopback_config_xml(16), "smaller loopback"});
    FAIL() << "expected a refusal";
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr("already open"));
    EXPECT_THAT(e.what(), HasSubstr("smaller loopback"));
  }
}

TEST(DdsConfig, BadDomainIdRefused) {
  for (const int bad : {-1, 233, 1000}) {
    try {
      Participant participant(testing::loopback_options(bad));
      FAIL() << "domain " << bad << " accepted";
    } catch (const DdsError& e) {
      EXPECT_THAT(e.what(), HasSubstr("domain id must be in 0..232, got " + std::to_string(bad)));
    }
  }
}

TEST(DdsConfig, MissingConfigFileRefusedNamingIt) {
  const std::string path = temp_path("does-not-exist.xml");
  try {
    resolve_dds_config(path, "", test_domain(3));
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("cannot be read"));
  }
}

TEST(DdsConfig, MalformedConfigFileRefusedNamingIt) {
  const int domain_id = test_domain(4);
  // Names an interface (passes our checks) but has an element Cyclone does not know.
  std::string xml = loopback_config_xml(8);
  xml.replace(xml.find("<AllowMulticast>"), 0, "<AllowMultycast>false</AllowMultycast>");
  const std::string path = write_temp("malformed.xml", xml);
  ParticipantOptions options = testing::loopback_options(domain_id);
  options.config_file = path;
  try {
    Participant participant(options);
    FAIL() << "malformed configuration accepted";
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("domain " + std::to_string(domain_id)));
  }
  std::remove(path.c_str());
}

TEST(DdsConfig, BrokenXmlRefused) {
  const std::string path = write_temp(
      "broken.xml", "<CycloneDDS><Domain id=\"any\"><General><NetworkInterface name=\"lo\"/>");
  ParticipantOptions options = testing::loopback_options(test_domain(5));
  options.config_file = path;
  EXPECT_THROW(Participant participant(options), DdsError);
  std::remove(path.c_str());
}

TEST(DdsConfig, ConfigWithoutInterfaceRefused) {
  const std::string path =
      write_temp("no-interface.xml",
                 "<CycloneDDS><Domain id=\"any\"><General><AllowMulticast>false</AllowMulticast>"
                 "</General></Domain></CycloneDDS>");
  try {
    resolve_dds_config(path, "", test_domain(6));
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("names no network interface"));
  }
  std::remove(path.c_str());
}

TEST(DdsConfig, ConfigForAnotherDomainIdRefused) {
  std::string xml = loopback_config_xml(8);
  xml.replace(xml.find("id=\"any\""), 8, "id=\"3\"");
  const std::string path = write_temp("other-domain.xml", xml);
  try {
    resolve_dds_config(path, "", test_domain(7));
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr("configures domain id 3 only"));
  }
  std::remove(path.c_str());
}

TEST(DdsConfig, ExplicitFileBeatsEnvironmentBeatsBuiltIn) {
  const std::string file = write_temp("explicit.xml", loopback_config_xml(20));
  const std::string env_file = write_temp("env.xml", loopback_config_xml(24));
  const std::string env_uri = "file://" + env_file;
  const int domain_id = test_domain(8);
  EXPECT_THAT(resolve_dds_config(file, env_uri, domain_id).source, HasSubstr(file));
  const EffectiveDdsConfig from_env = resolve_dds_config("", env_uri, domain_id);
  EXPECT_EQ(from_env.text, env_uri);
  EXPECT_THAT(from_env.source, HasSubstr("CYCLONEDDS_URI"));
  // Cyclone accepts the URI form as the domain configuration.
  Participant participant(Domain::open(domain_id, from_env));
  EXPECT_GT(participant.handle(), 0);
}

TEST(DdsConfig, UnreadableEnvironmentFileRefusedNamingIt) {
  try {
    resolve_dds_config("", "file:///nonexistent/cyclone.xml", test_domain(9));
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/cyclone.xml"));
  }
}

TEST(DdsConfig, MultiHostConfigAcceptedByCyclone) {
  MultiHostConfig config;
  config.interface_name = "lo";
  config.peers = {"127.0.0.1"};
  config.max_participants = 40;
  const std::string xml = multihost_config_xml(config);
  EXPECT_THAT(xml, HasSubstr("<MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"));
  EXPECT_THAT(xml, HasSubstr("<MaxMessageSize>"));
  const int domain_id = test_domain(10);
  Participant participant(Domain::open(domain_id, {xml, "dds-config output"}));
  EXPECT_GT(participant.handle(), 0);
}

TEST(DdsConfig, MultiHostConfigValidatesFields) {
  MultiHostConfig config;
  config.interface_name = "eth0";
  EXPECT_THROW(multihost_config_xml(config), DdsError);  // no peers
  config.peers = {"10.0.0.2", "bad host"};
  EXPECT_THROW(multihost_config_xml(config), DdsError);
  config.peers = {"10.0.0.2"};
  config.max_participants = 0;
  EXPECT_THROW(multihost_config_xml(config), DdsError);
  config.max_participants = 8;
  config.interface_name = "eth0\"/><x";
  EXPECT_THROW(multihost_config_xml(config), DdsError);
}

// The message multihost_config_xml refuses `config` with; empty if it is accepted.
std::string refusal(const MultiHostConfig& config) {
  try {
    multihost_config_xml(config);
  } catch (const DdsError& e) {
    return e.what();
  }
  return "";
}

TEST(DdsConfig, MultiHostConfigRefusesWhatDoesNotFitCyclonesPorts) {
  MultiHostConfig config;
  config.interface_name = "eth0";
  config.peers = {"10.0.0.1", "10.0.0.2"};
  config.max_participants = 62;
  config.domain_id = 232;  // highest index 62: port 7400 + 58000 + 11 + 124 = 65535
  EXPECT_THAT(multihost_config_xml(config), HasSubstr("<Domain id=\"232\">"));
  config.max_participants = 63;
  EXPECT_THAT(refusal(config), HasSubstr("domain 232 with max participants 63 needs UDP port "
                                         "65537"));
  EXPECT_THAT(refusal(config), HasSubstr("use at most 62 participants"));
  config.domain_id = -1;  // any domain: the file says so, ports checked where it is used
  EXPECT_THAT(multihost_config_xml(config), HasSubstr("<Domain id=\"any\">"));
  config.max_participants = kMaxParticipants + 1;
  EXPECT_THAT(refusal(config), HasSubstr("must be in 1..120, got 121"));
  EXPECT_THAT(refusal(config), HasSubstr("7400 + 250 x domain + 10 + 2i"));
  config.max_participants = 8;
  config.peers = {"10.0.0.1", "10.0.0.2", "10.0.0.1"};
  EXPECT_THAT(refusal(config), HasSubstr("peer '10.0.0.1' is listed twice"));
  config.peers = {"10.0.0.1", "10.0.0.256"};
  EXPECT_THAT(refusal(config), HasSubstr("peer '10.0.0.256' is not an IPv4 address"));
  config.peers = {"10.0.0.1", "host-b.lan"};  // names are Cyclone's to resolve
  EXPECT_EQ(refusal(config), "");
  config.lease_duration_s = 0.2;
  EXPECT_THAT(refusal(config), HasSubstr("lease duration must be in"));
  config.lease_duration_s = 2.5;
  EXPECT_THAT(multihost_config_xml(config), HasSubstr("<LeaseDuration>2500 ms</LeaseDuration>"));
}

// A peer is one host: the wildcard, broadcast and multicast addresses are refused by name,
// by validate() and by the command (nothing written); a subnet's broadcast address is
// refused where the interface is known.
TEST(DdsConfig, RefusesWildcardBroadcastAndMulticastPeers) {
  MultiHostConfig config;
  config.interface_name = "eth0";
  const auto refusal = [&](const std::string& peer) {
    config.peers = {"10.0.0.1", peer};
    try {
      config.validate();
      return std::string();
    } catch (const DdsError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_THAT(refusal("0.0.0.0"), HasSubstr("peer '0.0.0.0' is a wildcard address"));
  EXPECT_THAT(refusal("0.1.2.3"), HasSubstr("wildcard address (0.0.0.0/8)"));
  EXPECT_THAT(refusal("255.255.255.255"), HasSubstr("peer '255.255.255.255' is the broadcast"));
  EXPECT_THAT(refusal("224.0.0.1"), HasSubstr("peer '224.0.0.1' is a multicast address"));
  EXPECT_THAT(refusal("239.255.0.1"), HasSubstr("multicast address (224.0.0.0/4)"));
  EXPECT_THAT(refusal("240.0.0.1"), HasSubstr("reserved address"));
  EXPECT_EQ(refusal("10.0.0.255"), "");  // a host or a broadcast: only the interface knows
  EXPECT_EQ(refusal("223.255.255.254"), "");
  EXPECT_THROW(check_peers_on_interface({"10.0.0.1", "10.0.0.255"}, {"10.0.0.255"}, "eth0"),
               DdsError);
  EXPECT_NO_THROW(check_peers_on_interface({"10.0.0.1", "10.0.0.2"}, {"10.0.0.255"}, "eth0"));
  // lo is 127.0.0.1/8: its subnet's broadcast address, from address and mask.
  const std::vector<std::string> lo_broadcast = interface_broadcast_addresses("lo");
  EXPECT_NE(std::find(lo_broadcast.begin(), lo_broadcast.end(), "127.255.255.255"),
            lo_broadcast.end());
  EXPECT_EQ(std::find(lo_broadcast.begin(), lo_broadcast.end(), "127.0.0.1"), lo_broadcast.end());

  const std::string out = temp_path("dds-config-peers.xml");
  const std::string log = temp_path("dds-config-peers.log");
  for (const std::string peer : {"0.0.0.0", "255.255.255.255", "239.255.0.1", "127.255.255.255"}) {
    const std::string command = std::string(CIMARL_BINARY) +
                                " dds-config --interface lo --peers 127.0.0.1," + peer + " --out " +
                                out + " 2>" + log;
    EXPECT_NE(std::system(command.c_str()), 0) << command;
    EXPECT_THAT(read_file(log), HasSubstr("peer '" + peer + "' is ")) << command;
    EXPECT_FALSE(std::filesystem::exists(out)) << command;
  }
  std::remove(log.c_str());
}

TEST(DdsConfig, DiscoveryLoadIsPeersTimesIndicesPerAnnouncement) {
  MultiHostConfig config;
  config.interface_name = "eth0";
  for (int i = 1; i <= 10; ++i) config.peers.push_back("10.0.0." + std::to_string(i));
  config.max_participants = 32;
  const DiscoveryLoad standard = discovery_load(config);  // 10 s lease: every 8 s
  EXPECT_EQ(standard.datagrams_per_announcement, 320);
  EXPECT_DOUBLE_EQ(standard.announcement_period_s, 8.0);
  EXPECT_DOUBLE_EQ(standard.datagrams_per_s, 40.0);
  config.lease_duration_s = 2;
  EXPECT_DOUBLE_EQ(discovery_load(config).announcement_period_s, 1.6);
}

TEST(DdsConfig, ShortLeaseConfigAcceptedByCyclone) {
  MultiHostConfig config;
  config.interface_name = "lo";
  config.peers = {"127.0.0.1"};
  config.lease_duration_s = 2;
  const int domain_id = test_domain(12);
  config.domain_id = domain_id;
  Participant participant(Domain::open(domain_id, {multihost_config_xml(config), "short lease"}));
  EXPECT_GT(participant.handle(), 0);
}

TEST(DdsConfig, DdsConfigCommandRefusesNumbersCycloneCannotTake) {
  const std::string out = temp_path("dds-config-refused.xml");
  const std::string log = temp_path("dds-config-refused.log");
  const std::string base = std::string(CIMARL_BINARY) + " dds-config --interface lo --out " + out;
  struct Case {
    std::string args, message;
  };
  for (const Case& c :
       {Case{" --peers 127.0.0.1 --domain 232 --max-participants 100",
             "domain 232 with max participants 100 needs UDP port 65611"},
        Case{" --peers 127.0.0.1,10.231.0.2,127.0.0.1", "peer '127.0.0.1' is listed twice"},
        Case{" --peers 127.0.0.1,10.231.0.300", "peer '10.231.0.300' is not an IPv4 address"}}) {
    const std::string command = base + c.args + " 2>" + log;
    EXPECT_NE(std::system(command.c_str()), 0) << command;
    EXPECT_THAT(read_file(log), HasSubstr(c.message)) << command;
    EXPECT_FALSE(std::filesystem::exists(out)) << command;
  }
  // Many peers at many indices: written, with a warning that says what it costs.
  std::string peers = "127.0.0.1";
  for (int i = 1; i <= 40; ++i) peers += ",10.231.1." + std::to_string(i);
  const std::string command = base + " --peers " + peers + " --max-participants 120 2>" + log;
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  EXPECT_THAT(read_file(log),
              HasSubstr("41 peers x 120 participant indices: every process sends 4920 discovery "
                        "datagrams every 8.0 s"));
  std::remove(out.c_str());
  std::remove(log.c_str());
}

TEST(DdsConfig, DdsConfigCommandOutputAcceptedByCyclone) {
  const std::string out = temp_path("dds-config-out.xml");
  const std::string command = std::string(CIMARL_BINARY) +
                              " dds-config --interface lo --peers 127.0.0.1 --max-participants 12"
                              " --out " +
                              out;
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  ParticipantOptions options = testing::loopback_options(test_domain(11));
  options.config_file = out;
  Participant participant(options);
  EXPECT_THAT(participant.domain().config().text,
              HasSubstr("<MaxAutoParticipantIndex>12</MaxAutoParticipantIndex>"));
  std::remove(out.c_str());
}

TEST(DdsConfig, PeersCompletedWithThisHost) {
  // This host listed (by address or name): nothing added.
  EXPECT_TRUE(complete_peers({"10.0.0.1", "10.0.0.2"}, {"10.0.0.2"}, "b", "eth0").added.empty());
  EXPECT_TRUE(complete_peers({"a", "b"}, {"10.0.0.2"}, "b", "eth0").added.empty());
  // Only the other hosts listed: this host's address on the interface is added.
  const CompletedPeers added = complete_peers({"10.0.0.1"}, {"10.0.0.2", "10.0.0.3"}, "b", "eth0");
  EXPECT_EQ(added.added, "10.0.0.2");
  EXPECT_EQ(added.peers, (std::vector<std::string>{"10.0.0.1", "10.0.0.2"}));
  EXPECT_TRUE(added.warning.empty());
  // The interface is not on this host: nothing to add, a warning naming it.
  const CompletedPeers other = complete_peers({"10.0.0.1"}, {}, "b", "ens3");
  EXPECT_EQ(other.peers, (std::vector<std::string>{"10.0.0.1"}));
  EXPECT_THAT(other.warning, HasSubstr("interface ens3 has no IPv4 address on this host"));
}

TEST(DdsConfig, DdsConfigCommandAddsThisHostWhenOnlyOthersAreListed) {
  const std::string out = temp_path("dds-config-others.xml");
  const std::string log = temp_path("dds-config-others.log");
  const std::string command = std::string(CIMARL_BINARY) +
                              " dds-config --interface lo --peers 10.231.9.9 --out " + out + " 2>" +
                              log;
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const std::string xml = read_file(out);
  EXPECT_THAT(xml, HasSubstr("<Peer address=\"10.231.9.9\"/>"));
  EXPECT_THAT(xml, HasSubstr("<Peer address=\"127.0.0.1\"/>"));  // lo's own address
  EXPECT_THAT(read_file(log), HasSubstr("added this host's address 127.0.0.1 (interface lo)"));
  std::remove(out.c_str());
  std::remove(log.c_str());
}

// tests/support/test_domains.h: distinct domains per key, held against other processes, and
// CYCLONEDDS_URI cleared.
TEST(TestDomains, ClaimedPerKeyAndExcludeOtherProcesses) {
  setenv("CYCLONEDDS_URI", "file:///nonexistent.xml", 1);
  const int a = test_domain(40), b = test_domain(41);
  EXPECT_EQ(std::getenv("CYCLONEDDS_URI"), nullptr);
  EXPECT_NE(a, b);
  EXPECT_EQ(test_domain(40), a);
  for (const int d : {a, b}) {
    EXPECT_GE(d, test_support::kFirstTestDomain);
    EXPECT_LE(d, test_support::kLastTestDomain);
  }
  const pid_t child = fork();
  if (child == 0) _exit(test_support::try_claim_domain(a) ? 1 : 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "another process claimed " << a;
}

// --secure: the <Security> element inside <Domain>, still bound to loopback; files named.
TEST(DdsConfig, SecureLoopbackConfigHasSecurityInsideDomain) {
  const SecurityFiles files = SecurityFiles::in_directory("/sec", "worker");
  const std::string xml = loopback_config_xml(32, {}, &files);
  EXPECT_THAT(xml, HasSubstr("<NetworkInterface name=\"lo\"/>"));
  EXPECT_THAT(xml,
              HasSubstr("<IdentityCertificate>file:/sec/worker/cert.pem</IdentityCertificate>"));
  EXPECT_THAT(xml, HasSubstr("<IdentityCA>file:/sec/ca.pem</IdentityCA>"));
  EXPECT_THAT(xml, HasSubstr("<PrivateKey>file:/sec/worker/key.pem</PrivateKey>"));
  EXPECT_THAT(xml, HasSubstr("<Governance>file:/sec/governance.p7s</Governance>"));
  EXPECT_THAT(xml, HasSubstr("<PermissionsCA>file:/sec/ca.pem</PermissionsCA>"));
  EXPECT_THAT(xml, HasSubstr("<Permissions>file:/sec/worker/permissions.p7s</Permissions>"));
  EXPECT_LT(xml.find("<Security>"), xml.find("</Domain>"));
  EXPECT_EQ(loopback_config_xml(32).find("Security"), std::string::npos);
}

TEST(DdsConfig, SecurityFilesRefusedNamingTheMissingFile) {
  const std::string dir = temp_path("security-missing");
  try {
    SecurityFiles::in_directory(dir, "replay").check_readable();
    FAIL() << "no error for a missing security directory";
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr(std::filesystem::path(dir + "/ca.pem").lexically_normal().string()));
    EXPECT_THAT(e.what(), HasSubstr("replay"));
  }
  EXPECT_THROW(SecurityFiles::in_directory("/a<b", "worker"), DdsError);
  EXPECT_THROW(SecurityFiles::in_directory("/sec", "Worker/../x"), DdsError);
}

TEST(DdsConfig, SecureUserConfigGetsSecurityFragmentUnlessItHasOne) {
  const SecurityFiles files = SecurityFiles::in_directory("/sec", "learner");
  const std::string plain = write_temp("secure-user.xml", loopback_config_xml(8));
  const EffectiveDdsConfig c = resolve_dds_config(plain, "", 3, 8, &files);
  EXPECT_THAT(c.text, HasSubstr(",<CycloneDDS"));
  EXPECT_THAT(c.text, HasSubstr("file:/sec/learner/cert.pem"));
  EXPECT_THAT(c.source, HasSubstr("role learner"));
  const std::string own = write_temp("secure-own.xml", loopback_config_xml(8, {}, &files));
  try {
    resolve_dds_config(own, "", 3, 8, &files);
    FAIL() << "a configuration with its own <Security> was combined with --secure";
  } catch (const DdsError& e) {
    EXPECT_THAT(e.what(), HasSubstr(own));
  }
  EXPECT_NO_THROW(resolve_dds_config(own, "", 3, 8, nullptr));
}

}  // namespace
}  // namespace cimarl::dds
