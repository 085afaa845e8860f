// Cyclone DDS XML configurations: the built-in loopback-only one, the multi-host one
// written by `cimarl dds-config`, and the rule that picks the configuration a process uses.
//
// Networking rule: Cyclone never picks a network interface by itself. The default binds to
// `lo` without multicast; another interface is used only if the user's configuration names it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/dds/security.h"

namespace cimarl::dds {

// Message and buffer sizes for ~1 MB samples (policy weights) and ~50 KB transition batches.
// Values are ones Cyclone 0.10.2 accepts (tested in tests/dds/dds_config_test.cc).
struct TransportTuning {
  uint32_t max_message_size = 65500;                  // bytes per UDP datagram (<= 65500)
  uint32_t fragment_size = 16000;                     // bytes per DDSI data fragment
  uint32_t socket_receive_buffer = 8u << 20;          // requested minimum, bytes
  uint32_t writer_history_high_watermark = 8u << 20;  // WhcHigh: unacked bytes per writer

  void validate() const;  // throws DdsError naming the field and value
};

// The built-in configuration: interface `lo`, AllowMulticast false, unicast peer 127.0.0.1,
// ParticipantIndex auto, MaxAutoParticipantIndex = max_participants (participants per host
// per domain; 1..120). Applies to any domain id. With `security`, the <Security> element of
// that role's identity is inside <Domain> (files are not checked here: check_readable()).
std::string loopback_config_xml(int max_participants = 32, const TransportTuning& tuning = {},
                                const SecurityFiles* security = nullptr);

// Multi-host configuration: one named interface, no multicast, unicast discovery of `peers`
// (host names or addresses; list every host, this one included).
//
// Cyclone's limits it is checked against (validate): participant index i of domain d uses
// UDP ports 7400 + 250 d + 10 + 2 i and + 11, so at most kMaxParticipants indices fit a
// domain's 250 ports, and with a domain id all ports must be <= 65535; peers must be distinct
// and an address must be one (Cyclone refuses the whole domain over one bad peer).
struct MultiHostConfig {
  std::string interface_name;
  std::vector<std::string> peers;
  int max_participants = 32;
  // Participant lease (Discovery/LeaseDuration): how long a silent peer counts as alive.
  // 0: Cyclone's default, 10 s. Participants announce themselves every 0.8 x lease.
  double lease_duration_s = 0;
  int domain_id = -1;  // >= 0: the file is for this domain only and its ports are checked
  TransportTuning tuning;
  bool secure = false;  // true: <Security> of `security` inside <Domain>
  SecurityFiles security;

  void validate() const;  // throws DdsError naming the field and value
};
std::string multihost_config_xml(const MultiHostConfig& config);

// Unicast discovery traffic of a configuration: Cyclone sends each participant's SPDP
// announcement to every peer at each of the participant indices 0..MaxAutoParticipantIndex-1,
// every 0.8 x lease (at most every 8 s with the default 10 s lease).
struct DiscoveryLoad {
  int64_t datagrams_per_announcement = 0;  // per participant: peers x max_participants
  double announcement_period_s = 0;
  double datagrams_per_s = 0;  // per participant
};
DiscoveryLoad discovery_load(const MultiHostConfig& config);
// Above this many datagrams per announcement `cimarl dds-config` warns (docs/SCALING.md).
constexpr int64_t kDiscoveryDatagramsWarning = 4096;

// Highest UDP port participant index `participant_index` of domain `domain_id` uses.
constexpr int64_t highest_port(int domain_id, int participant_index) {
  return 7400 + 250 * static_cast<int64_t>(domain_id) + 11 + 2 * participant_index;
}

// Peers of a multi-host configuration completed for this host: without multicast two roles on
// one host find each other only if the peers include this host (Cyclone sends discovery to
// the listed addresses alone). `own_addresses` are this host's addresses on the configured
// interface, `hostname` its name. If no peer is one of them, the first own address is added;
// without own addresses (the interface is not on this host: the file is for another one)
// nothing can be added and `warning` says what to do.
struct CompletedPeers {
  std::vector<std::string> peers;
  std::string added;    // the address added, or empty
  std::string warning;  // empty unless this host could not be added
};
CompletedPeers complete_peers(const std::vector<std::string>& peers,
                              const std::vector<std::string>& own_addresses,
                              const std::string& hostname, const std::string& interface_name);

// IPv4 addresses of a network interface of this host (empty if it has none or no such
// interface exists).
std::vector<std::string> interface_addresses(const std::string& interface_name);
// The broadcast addresses of its IPv4 subnets, from address and mask (10.0.0.255 for
// 10.0.0.1/24; none for /31 and /32).
std::vector<std::string> interface_broadcast_addresses(const std::string& interface_name);
// Throws DdsError if a peer is one of `broadcast_addresses` (those of `interface_name`).
// MultiHostConfig::validate refuses 0.0.0.0/8, 255.255.255.255, multicast and 240.0.0.0/4
// wherever it runs; a subnet's broadcast address is known only on a host of that subnet.
void check_peers_on_interface(const std::vector<std::string>& peers,
                              const std::vector<std::string>& broadcast_addresses,
                              const std::string& interface_name);

// The configuration a process hands to dds_create_domain, and where it came from.
struct EffectiveDdsConfig {
  std::string text;    // XML, or a Cyclone URI list (file://...), as dds_create_domain takes
  std::string source;  // "built-in loopback configuration", "file X", "CYCLONEDDS_URI=..."
  // The built-in loopback configuration: Domain::open binds the domain's sockets to `lo`
  // (common/dds/loopback_sockets.h). A user's configuration is used as it is.
  bool loopback_only = false;
};

// Order: `explicit_file` (--dds-config) > `env_uri` (CYCLONEDDS_URI, empty = unset) >
// the built-in loopback configuration. A user configuration must name a network interface
// (cimarl refuses to let Cyclone pick one) and must not be restricted to another domain id
// than `domain_id`; errors name the file.
// With `security` (--secure): the built-in configuration gets the <Security> element; a
// user configuration gets it as a second fragment and must not have its own <Security>.
EffectiveDdsConfig resolve_dds_config(const std::string& explicit_file, const std::string& env_uri,
                                      int domain_id, int max_participants = 32,
                                      const SecurityFiles* security = nullptr);

// As above with env_uri = getenv("CYCLONEDDS_URI").
EffectiveDdsConfig resolve_dds_config(const std::string& explicit_file, int domain_id,
                                      int max_participants = 32,
                                      const SecurityFiles* security = nullptr);

// Participants (processes) per host and domain a configuration allows: the ports of 120 fit
// a domain's 250.
constexpr int kMaxParticipants = 120;

// Lease durations dds-config writes (Cyclone takes up to an hour).
constexpr double kMinLeaseDurationS = 0.5;
constexpr double kMaxLeaseDurationS = 3600;

// Domain ids Cyclone can map to UDP ports (7400 + 250 x id).
constexpr int kMaxDomainId = 232;
void validate_domain_id(int domain_id);  // throws DdsError naming the value

}  // namespace cimarl::dds
