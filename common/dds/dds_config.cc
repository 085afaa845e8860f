#include "common/dds/dds_config.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>

#include "common/dds/error.h"
#include "common/files.h"

namespace cimarl::dds {
namespace {

void validate_max_participants(int max_participants) {
  if (max_participants < 1 || max_participants > kMaxParticipants) {
    throw DdsError("max participants (MaxAutoParticipantIndex) must be in 1.." +
                   std::to_string(kMaxParticipants) + ", got " + std::to_string(max_participants) +
                   ": participant index i uses UDP ports 7400 + 250 x domain + 10 + 2i and + 11, "
                   "and a domain has 250 ports; run more processes per host on another domain");
  }
}

// A peer made of digits and dots is meant as an IPv4 address: Cyclone refuses the domain
// ("not a valid address") if it is none.
void validate_peer_address(const std::string& peer) {
  if (peer.find_first_not_of("0123456789.") != std::string::npos) return;
  in_addr parsed{};
  if (inet_pton(AF_INET, peer.c_str(), &parsed) != 1) {
    throw DdsError("peer '" + peer + "' is not an IPv4 address");
  }
  // A peer is one host: discovery sent to these would reach every host of a network, or
  // none (Cyclone's unicast discovery expects one address per peer).
  const uint32_t a = ntohl(parsed.s_addr);
  if ((a >> 24) == 0) {
    throw DdsError("peer '" + peer + "' is a wildcard address (0.0.0.0/8), not a host");
  }
  if (a == 0xffffffffu) throw DdsError("peer '" + peer + "' is the broadcast address, not a host");
  if ((a >> 28) == 0xe) {
    throw DdsError("peer '" + peer + "' is a multicast address (224.0.0.0/4), not a host");
  }
  if ((a >> 28) == 0xf) {
    throw DdsError("peer '" + peer + "' is a reserved address (240.0.0.0/4), not a host");
  }
}

std::string duration_text(double seconds) {
  return std::to_string(static_cast<int64_t>(std::llround(seconds * 1000))) + " ms";
}

// Interface and host names end up in XML attributes: refuse anything needing escapes.
void validate_xml_token(const std::string& value, const std::string& field) {
  if (value.empty()) throw DdsError(field + " is empty");
  for (const char c : value) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ||
                    c == '_' || c == ':' || c == '%';
    if (!ok) throw DdsError(field + " '" + value + "' contains the character '" + c + "'");
  }
}

std::string config_xml(const std::string& interface_name, const std::vector<std::string>& peers,
                       int max_participants, const TransportTuning& tuning,
                       const SecurityFiles* security, double lease_duration_s = 0,
                       int domain_id = -1) {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<CycloneDDS xmlns=\"https://cdds.io/config\">\n"
      << "  <Domain id=\"" << (domain_id >= 0 ? std::to_string(domain_id) : "any") << "\">\n"
      << "    <General>\n"
      << "      <Interfaces><NetworkInterface name=\"" << interface_name << "\"/></Interfaces>\n"
      << "      <AllowMulticast>false</AllowMulticast>\n"
      << "      <MaxMessageSize>" << tuning.max_message_size << "B</MaxMessageSize>\n"
      << "      <FragmentSize>" << tuning.fragment_size << "B</FragmentSize>\n"
      << "    </General>\n"
      << "    <Discovery>\n"
      << "      <ParticipantIndex>auto</ParticipantIndex>\n"
      << "      <MaxAutoParticipantIndex>" << max_participants << "</MaxAutoParticipantIndex>\n"
      << "      <Peers>\n";
  for (const auto& peer : peers) xml << "        <Peer address=\"" << peer << "\"/>\n";
  xml << "      </Peers>\n";
  if (lease_duration_s > 0) {
    xml << "      <LeaseDuration>" << duration_text(lease_duration_s) << "</LeaseDuration>\n";
  }
  xml << "    </Discovery>\n"
      << "    <Internal>\n"
      << "      <SocketReceiveBufferSize min=\"" << tuning.socket_receive_buffer << "B\"/>\n"
      << "      <Watermarks><WhcHigh>" << tuning.writer_history_high_watermark
      << "B</WhcHigh></Watermarks>\n"
      << "    </Internal>\n";
  if (security != nullptr) xml << security_xml(*security, 4);
  xml << "  </Domain>\n"
      << "</CycloneDDS>\n";
  return xml.str();
}

// The text of a user configuration, for the checks below: inline XML as is, otherwise the
// contents of each file in Cyclone's comma-separated list ("file://path" or a plain path).
std::string user_config_contents(const std::string& config, const std::string& source) {
  const size_t first = config.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && config[first] == '<') return config;
  std::string contents;
  std::stringstream list(config);
  std::string item;
  while (std::getline(list, item, ',')) {
    const size_t b = item.find_first_not_of(" \t");
    const size_t e = item.find_last_not_of(" \t");
    if (b == std::string::npos) continue;
    item = item.substr(b, e - b + 1);
    if (item.rfind("file://", 0) == 0) item = item.substr(7);
    try {
      contents += read_file(item);
    } catch (const std::exception& err) {
      throw DdsError(source + ": cannot read configuration file '" + item + "'");
    }
  }
  return contents;
}

void check_user_config(const std::string& contents, const std::string& source, int domain_id) {
  static const std::regex kInterface(R"(<\s*(NetworkInterface|NetworkInterfaceAddress)\b)");
  if (!std::regex_search(contents, kInterface)) {
    throw DdsError(source +
                   " names no network interface (General/Interfaces/NetworkInterface); "
                   "cimarl does not let Cyclone pick one");
  }
  static const std::regex kDomainId(R"(<\s*Domain\s+id\s*=\s*"([^"]*)\")");
  for (auto it = std::sregex_iterator(contents.begin(), contents.end(), kDomainId);
       it != std::sregex_iterator(); ++it) {
    const std::string id = (*it)[1].str();
    if (id != "any" && id != std::to_string(domain_id)) {
      throw DdsError(source + " configures domain id " + id + " only, but domain " +
                     std::to_string(domain_id) +
                     " is used (Cyclone would fall back to defaults); use id=\"any\"");
    }
  }
}

}  // namespace

void TransportTuning::validate() const {
  if (max_message_size < 1400 || max_message_size > 65500) {
    throw DdsError("max_message_size must be in 1400..65500 bytes, got " +
                   std::to_string(max_message_size));
  }
  if (fragment_size < 1024 || fragment_size > max_message_size) {
    throw DdsError("fragment_size must be in 1024..max_message_size bytes, got " +
                   std::to_string(fragment_size));
  }
  if (writer_history_high_watermark < (64u << 10)) {
    throw DdsError("writer_history_high_watermark must be >= 64 KiB, got " +
                   std::to_string(writer_history_high_watermark));
  }
}

std::string loopback_config_xml(int max_participants, const TransportTuning& tuning,
                                const SecurityFiles* security) {
  validate_max_participants(max_participants);
  tuning.validate();
  return config_xml("lo", {"127.0.0.1"}, max_participants, tuning, security);
}

void MultiHostConfig::validate() const {
  validate_xml_token(interface_name, "interface");
  if (peers.empty()) throw DdsError("peers: at least one peer is required");
  for (size_t i = 0; i < peers.size(); ++i) {
    validate_xml_token(peers[i], "peer");
    validate_peer_address(peers[i]);
    if (std::find(peers.begin(), peers.begin() + static_cast<std::ptrdiff_t>(i), peers[i]) !=
        peers.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw DdsError("peer '" + peers[i] + "' is listed twice");
    }
  }
  validate_max_participants(max_participants);
  if (lease_duration_s != 0 &&
      !(lease_duration_s >= kMinLeaseDurationS && lease_duration_s <= kMaxLeaseDurationS)) {
    throw DdsError("lease duration must be in " + std::to_string(kMinLeaseDurationS) + ".." +
                   std::to_string(kMaxLeaseDurationS) + " s, got " +
                   std::to_string(lease_duration_s));
  }
  if (domain_id >= 0) {
    validate_domain_id(domain_id);
    // Cyclone tries indices 0..MaxAutoParticipantIndex; the last one must still be a port.
    const int64_t top = highest_port(domain_id, max_participants);
    if (top > 65535) {
      int fit = 0;
      while (fit < max_participants && highest_port(domain_id, fit + 1) <= 65535) ++fit;
      throw DdsError("domain " + std::to_string(domain_id) + " with max participants " +
                     std::to_string(max_participants) + " needs UDP port " + std::to_string(top) +
                     " (7400 + 250 x domain + 11 + 2 x max participants), above 65535: use at "
                     "most " +
                     std::to_string(fit) + " participants on this domain, or a lower domain id");
    }
  }
  tuning.validate();
}

std::string multihost_config_xml(const MultiHostConfig& config) {
  config.validate();
  return config_xml(config.interface_name, config.peers, config.max_participants, config.tuning,
                    config.secure ? &config.security : nullptr, config.lease_duration_s,
                    config.domain_id);
}

DiscoveryLoad discovery_load(const MultiHostConfig& config) {
  DiscoveryLoad load;
  load.datagrams_per_announcement =
      static_cast<int64_t>(config.peers.size()) * config.max_participants;
  // Cyclone 0.10 (q_xevent.c): 80 % of the lease below 10 s, else lease - 2 s, at most the
  // SPDPInterval of 30 s.
  const double lease = config.lease_duration_s > 0 ? config.lease_duration_s : 10.0;
  load.announcement_period_s = std::min(30.0, lease < 10 ? 0.8 * lease : lease - 2);
  load.datagrams_per_s =
      static_cast<double>(load.datagrams_per_announcement) / load.announcement_period_s;
  return load;
}

CompletedPeers complete_peers(const std::vector<std::string>& peers,
                              const std::vector<std::string>& own_addresses,
                              const std::string& hostname, const std::string& interface_name) {
  CompletedPeers out{peers, "", ""};
  for (const std::string& peer : peers) {
    const bool own =
        std::find(own_addresses.begin(), own_addresses.end(), peer) != own_addresses.end();
    if (own || (!hostname.empty() && peer == hostname) || peer == "localhost") return out;
  }
  if (!own_addresses.empty()) {
    out.added = own_addresses.front();
    out.peers.push_back(out.added);
    return out;
  }
  out.warning = "interface " + interface_name +
                " has no IPv4 address on this host, so this host could not be added to the "
                "peers; on the host that uses this file, list its own address in --peers too, "
                "or two roles on that host will not find each other";
  return out;
}

std::vector<std::string> interface_broadcast_addresses(const std::string& interface_name) {
  std::vector<std::string> addresses;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return addresses;
  for (const ifaddrs* it = list; it != nullptr; it = it->ifa_next) {
    if (it->ifa_addr == nullptr || it->ifa_addr->sa_family != AF_INET ||
        interface_name != it->ifa_name || it->ifa_netmask == nullptr) {
      continue;
    }
    // The subnet's broadcast address from address and mask (ifa_broadaddr is not reliable:
    // an address added without `brd` reports its own address there). /31 and /32 have none.
    const uint32_t addr =
        ntohl(reinterpret_cast<const sockaddr_in*>(it->ifa_addr)->sin_addr.s_addr);
    const uint32_t mask =
        ntohl(reinterpret_cast<const sockaddr_in*>(it->ifa_netmask)->sin_addr.s_addr);
    if (~mask <= 1u) continue;
    in_addr broadcast{};
    broadcast.s_addr = htonl(addr | ~mask);
    char text[INET_ADDRSTRLEN] = {};
    if (inet_ntop(AF_INET, &broadcast, text, sizeof(text)) != nullptr) {
      addresses.emplace_back(text);
    }
  }
  freeifaddrs(list);
  return addresses;
}

void check_peers_on_interface(const std::vector<std::string>& peers,
                              const std::vector<std::string>& broadcast_addresses,
                              const std::string& interface_name) {
  for (const std::string& peer : peers) {
    if (std::find(broadcast_addresses.begin(), broadcast_addresses.end(), peer) !=
        broadcast_addresses.end()) {
      throw DdsError("peer '" + peer + "' is the broadcast address of interface " + interface_name +
                     ", not a host");
    }
  }
}

std::vector<std::string> interface_addresses(const std::string& interface_name) {
  std::vector<std::string> addresses;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return addresses;
  for (const ifaddrs* it = list; it != nullptr; it = it->ifa_next) {
    if (it->ifa_addr == nullptr || it->ifa_addr->sa_family != AF_INET ||
        interface_name != it->ifa_name) {
      continue;
    }
    char text[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(it->ifa_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof(text)) != nullptr) {
      addresses.emplace_back(text);
    }
  }
  freeifaddrs(list);
  return addresses;
}

void validate_domain_id(int domain_id) {
  if (domain_id < 0 || domain_id > kMaxDomainId) {
    throw DdsError("domain id must be in 0.." + std::to_string(kMaxDomainId) + ", got " +
                   std::to_string(domain_id));
  }
}

EffectiveDdsConfig resolve_dds_config(const std::string& explicit_file, const std::string& env_uri,
                                      int domain_id, int max_participants,
                                      const SecurityFiles* security) {
  validate_domain_id(domain_id);
  // A user configuration is kept as it is; the <Security> element follows as a fragment.
  const auto secured = [security](EffectiveDdsConfig config, const std::string& contents) {
    if (security == nullptr) return config;
    static const std::regex kSecurity(R"(<\s*Security\b)");
    if (std::regex_search(contents, kSecurity)) {
      throw DdsError(config.source +
                     " has its own <Security> section and --secure was given: use one of them");
    }
    config.text += "," + security_fragment_xml(*security);
    config.source += " with DDS Security (role " + security->role + ")";
    return config;
  };
  if (!explicit_file.empty()) {
    const std::string source = "DDS configuration file '" + explicit_file + "'";
    std::string contents;
    try {
      contents = read_file(explicit_file);
    } catch (const std::exception&) {
      throw DdsError(source + " cannot be read");
    }
    check_user_config(contents, source, domain_id);
    return secured({contents, source}, contents);
  }
  if (!env_uri.empty()) {
    const std::string source = "CYCLONEDDS_URI='" + env_uri + "'";
    const std::string contents = user_config_contents(env_uri, source);
    check_user_config(contents, source, domain_id);
    return secured({env_uri, source}, contents);
  }
  if (security != nullptr) {
    return {loopback_config_xml(max_participants, {}, security),
            "built-in loopback configuration with DDS Security (role " + security->role + ")",
            true};
  }
  return {loopback_config_xml(max_participants), "built-in loopback configuration", true};
}

EffectiveDdsConfig resolve_dds_config(const std::string& explicit_file, int domain_id,
                                      int max_participants, const SecurityFiles* security) {
  const char* env = std::getenv("CYCLONEDDS_URI");
  return resolve_dds_config(explicit_file, env ? env : "", domain_id, max_participants, security);
}

}  // namespace cimarl::dds
