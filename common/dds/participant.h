// RAII owners of a Cyclone domain (created explicitly from a configuration, before any
// participant) and of a participant on it.
#pragma once

#include <memory>
#include <string>

#include <dds/dds.h>

#include "common/dds/dds_config.h"

namespace cimarl::dds {

// One Cyclone domain of this process. Cyclone allows one dds_create_domain per id per
// process, so domains are shared: open() returns the live one when the id is already open
// with the same configuration, and throws when it is open with a different one.
class Domain {
 public:
  // Validates the id, creates the domain from `config`; throws DdsError on any failure
  // (never falls through to a default domain).
  static std::shared_ptr<Domain> open(int domain_id, const EffectiveDdsConfig& config);

  ~Domain();
  Domain(const Domain&) = delete;
  Domain& operator=(const Domain&) = delete;

  int id() const { return domain_id_; }
  dds_entity_t handle() const { return handle_; }
  const EffectiveDdsConfig& config() const { return config_; }
  // UDP sockets bound to the device `lo` (config().loopback_only), else 0.
  int loopback_sockets() const { return loopback_sockets_; }

 private:
  Domain(int domain_id, dds_entity_t handle, EffectiveDdsConfig config);

  int domain_id_;
  dds_entity_t handle_;
  EffectiveDdsConfig config_;
  int loopback_sockets_ = 0;
};

// What a role needs to join DDS: mirrors config.proto's DdsConfig.
struct ParticipantOptions {
  int domain_id = 0;
  std::string config_file;  // --dds-config; empty: CYCLONEDDS_URI, else built-in loopback
  int max_participants = 32;
  // --secure: DDS Security with the identity of `security_role` in this directory
  // (deploy/make-security.sh); empty: none.
  std::string security_dir;
  std::string security_role;

  void validate() const;  // throws DdsError naming the field and value
};

// A participant on a Domain it keeps alive. Endpoints created from it must not outlive it.
class Participant {
 public:
  explicit Participant(std::shared_ptr<Domain> domain);
  // Resolves the configuration (resolve_dds_config; with security_dir, checks that the
  // role's files are readable first), opens the domain, creates the participant.
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t handle() const { return handle_; }
  const Domain& domain() const { return *domain_; }

 private:
  std::shared_ptr<Domain> domain_;
  dds_entity_t handle_ = 0;
};

}  // namespace cimarl::dds
