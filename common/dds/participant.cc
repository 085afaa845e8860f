#include "common/dds/participant.h"

#include <map>
#include <mutex>
#include <set>
#include <utility>

#include "common/dds/dds_log.h"
#include "common/dds/error.h"
#include "common/dds/loopback_sockets.h"

namespace cimarl::dds {
namespace {

constexpr int kMaxSecureDomainId = 230;  // Cyclone 0.10 refuses larger ids in governance files

std::recursive_mutex& registry_mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

// The domains this process has open, by id (Cyclone's own state is per process too).
std::map<int, std::weak_ptr<Domain>>& open_domains() {
  static std::map<int, std::weak_ptr<Domain>> domains;
  return domains;
}

}  // namespace

std::shared_ptr<Domain> Domain::open(int domain_id, const EffectiveDdsConfig& config) {
  validate_domain_id(domain_id);
  std::lock_guard<std::recursive_mutex> lock(registry_mutex());
  auto& domains = open_domains();
  if (auto it = domains.find(domain_id); it != domains.end()) {
    if (auto live = it->second.lock()) {
      if (live->config().text != config.text) {
        throw DdsError("domain " + std::to_string(domain_id) +
                       " is already open in this process with the " + live->config().source +
                       ", cannot open it with the " + config.source);
      }
      return live;
    }
  }
  install_dds_log_sink();
  // The sockets Cyclone opens for this domain are the UDP sockets that are new afterwards
  // (domains are only created here, under the registry lock).
  const auto sockets_before =
      config.loopback_only ? udp_sockets() : std::set<std::pair<int, uint64_t>>{};
  const dds_entity_t handle = dds_create_domain(domain_id, config.text.c_str());
  if (handle < 0) {
    throw DdsError("creating domain " + std::to_string(domain_id) + " from the " + config.source +
                       (handle == DDS_RETCODE_PRECONDITION_NOT_MET
                            ? " (the domain already exists in this process, created elsewhere)"
                            : " (Cyclone refused the configuration; its log says why)"),
                   handle);
  }
  std::shared_ptr<Domain> domain(new Domain(domain_id, handle, config));
  if (config.loopback_only) {
    std::set<std::pair<int, uint64_t>> created;
    for (const auto& s : udp_sockets()) {
      if (sockets_before.count(s) == 0) created.insert(s);
    }
    if (created.empty()) {
      throw DdsError("domain " + std::to_string(domain_id) +
                     ": found no UDP socket of Cyclone's to bind to loopback");
    }
    bind_to_device(created, "lo");  // throws; `domain` deletes the domain on the way out
    domain->loopback_sockets_ = static_cast<int>(created.size());
  }
  domains[domain_id] = domain;
  return domain;
}

Domain::Domain(int domain_id, dds_entity_t handle, EffectiveDdsConfig config)
    : domain_id_(domain_id), handle_(handle), config_(std::move(config)) {}

Domain::~Domain() {
  // Under the registry lock so that a concurrent open() of the same id waits for the delete.
  std::lock_guard<std::recursive_mutex> lock(registry_mutex());
  dds_delete(handle_);
}

void ParticipantOptions::validate() const {
  validate_domain_id(domain_id);
  if (max_participants < 1 || max_participants > 120) {
    throw DdsError("max_participants must be in 1..120, got " + std::to_string(max_participants));
  }
}

Participant::Participant(std::shared_ptr<Domain> domain) : domain_(std::move(domain)) {
  if (!domain_) throw DdsError("creating a participant: no domain");
  handle_ = check_entity(dds_create_participant(domain_->id(), nullptr, nullptr),
                         "creating a participant on domain " + std::to_string(domain_->id()) +
                             " (" + domain_->config().source + ")");
}

Participant::Participant(const ParticipantOptions& options)
    : Participant([&] {
        options.validate();
        if (options.security_dir.empty()) {
          return Domain::open(
              options.domain_id,
              resolve_dds_config(options.config_file, options.domain_id, options.max_participants));
        }
        if (options.domain_id > kMaxSecureDomainId) {
          throw DdsError("with DDS Security the domain id must be in 0.." +
                         std::to_string(kMaxSecureDomainId) +
                         " (the most Cyclone's access control accepts), got " +
                         std::to_string(options.domain_id));
        }
        const SecurityFiles security =
            SecurityFiles::in_directory(options.security_dir, options.security_role);
        security.check_readable();
        return Domain::open(options.domain_id,
                            resolve_dds_config(options.config_file, options.domain_id,
                                               options.max_participants, &security));
      }()) {}

Participant::~Participant() {
  if (handle_ > 0) dds_delete(handle_);
}

}  // namespace cimarl::dds
