#include "common/dds/validation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <sstream>

#include "common/dds/messages.h"
#include "common/log.h"
#include "common/random_streams.h"

namespace cimarl::dds {

const char* drop_reason_name(DropReason reason) {
  switch (reason) {
    case DropReason::kNone:
      return "none";
    case DropReason::kForeignRun:
      return "foreign_run";
    case DropReason::kFingerprintMismatch:
      return "fingerprint_mismatch";
    case DropReason::kBadSize:
      return "bad_size";
    case DropReason::kNonFinite:
      return "non_finite";
    case DropReason::kBadChecksum:
      return "bad_checksum";
    case DropReason::kOutOfRange:
      return "out_of_range";
    case DropReason::kOverLimit:
      return "over_limit";
    case DropReason::kOlderWire:
      return "older_wire";
  }
  return "unknown";
}

bool is_foreign(DropReason reason) {
  return reason == DropReason::kForeignRun || reason == DropReason::kFingerprintMismatch ||
         reason == DropReason::kOlderWire;
}

bool is_refusal(DropReason reason) { return reason == DropReason::kOverLimit; }

std::string describe_experiment(const ExperimentDescription& e) {
  std::ostringstream s;
  s << "scenario=" << e.scenario << " agents=" << e.n_agents << " obs_dim=" << e.obs_dim
    << " act_dim=" << e.act_dim << " algorithm=" << e.algorithm;
  if (e.wire_version >= 2) s << " wire=" << e.wire_version;
  return s.str();
}

uint64_t experiment_fingerprint(const ExperimentDescription& experiment) {
  uint64_t hash = 0xcbf29ce484222325ull;  // FNV-1a 64
  for (const char c : describe_experiment(experiment)) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ull;
  }
  return hash;
}

RunIdentity make_run_identity(const std::string& run_id, const ExperimentDescription& experiment) {
  ExperimentDescription older = experiment;
  older.wire_version = experiment.wire_version - 1;
  return RunIdentity{run_id, experiment_fingerprint(experiment),
                     older.wire_version >= 1 ? experiment_fingerprint(older) : 0};
}

bool all_finite(const float* data, size_t n) {
  // Exponent bits all ones = Inf or NaN; branch-free so the loop vectorises.
  uint32_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, data + i, sizeof bits);
    bad |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  return bad == 0;
}

DropReason check_identity(const char* run_id, uint64_t fingerprint, const RunIdentity& self) {
  if (run_id == nullptr || self.run_id != run_id) return DropReason::kForeignRun;
  if (fingerprint != self.fingerprint) {
    return self.older_wire_fingerprint != 0 && fingerprint == self.older_wire_fingerprint
               ? DropReason::kOlderWire
               : DropReason::kFingerprintMismatch;
  }
  return DropReason::kNone;
}

namespace {

bool same_shape(const cimarl_msg_TransitionBlock& b, const TransitionLayout& layout) {
  return b.n_agents == static_cast<uint32_t>(layout.n_agents) &&
         b.obs_dim == static_cast<uint32_t>(layout.obs_dim) &&
         b.act_dim == static_cast<uint32_t>(layout.act_dim);
}

// Every row's done, frozen and terminal entries exactly 0 or 1 (a block that passed
// validate_block): they are the row's last 2 N + 1 floats.
bool flags_are_flags(const cimarl_msg_TransitionBlock& b, const TransitionLayout& layout) {
  const size_t width = static_cast<size_t>(layout.row_width());
  const size_t first = static_cast<size_t>(layout.done_offset());
  for (size_t i = 0; i < b.count; ++i) {
    const float* row = b.rows._buffer + i * width;
    for (size_t k = first; k < width; ++k) {
      if (row[k] != 0.0f && row[k] != 1.0f) return false;
    }
  }
  return true;
}

// Every row's actions within [0, 1] (a block that passed validate_block).
bool actions_in_range(const cimarl_msg_TransitionBlock& b, const TransitionLayout& layout) {
  const size_t width = static_cast<size_t>(layout.row_width());
  const size_t first = static_cast<size_t>(layout.act_offset());
  const size_t n = static_cast<size_t>(layout.joint_act_dim());
  for (size_t i = 0; i < b.count; ++i) {
    const float* actions = b.rows._buffer + i * width + first;
    for (size_t k = 0; k < n; ++k) {
      if (actions[k] < -kActionRangeSlack || actions[k] > 1.0f + kActionRangeSlack) return false;
    }
  }
  return true;
}

}  // namespace

DropReason validate_block(const cimarl_msg_TransitionBlock& b, const TransitionLayout& expected) {
  if (!same_shape(b, expected)) return DropReason::kBadSize;
  if (b.rows._length != static_cast<uint64_t>(b.count) * expected.row_width()) {
    return DropReason::kBadSize;
  }
  if (!all_finite(b.rows._buffer, b.rows._length)) return DropReason::kNonFinite;
  return DropReason::kNone;
}

std::string block_size_detail(const cimarl_msg_TransitionBlock& b,
                              const TransitionLayout& expected) {
  if (!same_shape(b, expected) || b.count == 0) return "";
  if (b.rows._length == static_cast<uint64_t>(b.count) * expected.legacy_row_width()) {
    return "rows of " + std::to_string(expected.legacy_row_width()) +
           " floats: row format 1, from a build before per-agent episode ends; this build's "
           "rows (format " +
           std::to_string(TransitionLayout::kRowFormat) + ") have " +
           std::to_string(expected.row_width());
  }
  return "";
}

DropReason validate(const cimarl_msg_TransitionBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (const DropReason r = validate_block(msg.transitions, expected); r != DropReason::kNone) {
    return r;
  }
  const cimarl_msg_TransitionBlock& b = msg.transitions;
  if (b.count == 0 || msg.worker_id > streams::kMaxWorkerId || msg.sequence_number >= kMaxCount ||
      msg.policy_version >= kMaxCount) {
    return DropReason::kOutOfRange;
  }
  if (!actions_in_range(b, expected) || !flags_are_flags(b, expected)) {
    return DropReason::kOutOfRange;
  }
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_SampleRequest& msg, const RunIdentity& self) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (msg.batch_size == 0 || msg.n_batches == 0) return DropReason::kBadSize;
  if (msg.batch_size > kMaxRequestBatchSize || msg.n_batches > kMaxRequestBatches) {
    return DropReason::kOutOfRange;
  }
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_SampleBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (const DropReason r = validate_block(msg.transitions, expected); r != DropReason::kNone) {
    return r;
  }
  // The learner uses the rows as they came: done, frozen and terminal entries must be flags.
  return flags_are_flags(msg.transitions, expected) ? DropReason::kNone : DropReason::kOutOfRange;
}

DropReason validate(const cimarl_msg_SampleBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected, uint32_t batch_size) {
  if (const DropReason r = validate(msg, self, expected); r != DropReason::kNone) return r;
  return msg.transitions.count == batch_size ? DropReason::kNone : DropReason::kBadSize;
}

DropReason validate(const cimarl_msg_PolicyWeights& msg, const RunIdentity& self,
                    uint32_t expected_num_params) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (msg.params._length != msg.num_params ||
      (expected_num_params != 0 && msg.num_params != expected_num_params)) {
    return DropReason::kBadSize;
  }
  if (!all_finite(msg.params._buffer, msg.params._length)) return DropReason::kNonFinite;
  if (params_checksum(msg.params._buffer, msg.params._length) != msg.checksum) {
    return DropReason::kBadChecksum;
  }
  if (msg.version >= kMaxCount) return DropReason::kOutOfRange;
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_Status& msg, const RunIdentity& self) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (msg.role == nullptr || msg.experiment == nullptr ||
      (msg.episode_metrics._length > 0 && msg.episode_metrics._buffer == nullptr)) {
    return DropReason::kBadSize;
  }
  if (!std::isfinite(msg.episode_return)) return DropReason::kNonFinite;
  for (uint32_t i = 0; i < msg.episode_metrics._length; ++i) {
    if (!std::isfinite(msg.episode_metrics._buffer[i])) return DropReason::kNonFinite;
  }
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_Status& msg, const RunIdentity& self, uint32_t n_metrics) {
  if (const DropReason r = validate(msg, self); r != DropReason::kNone) return r;
  if (msg.episode_metrics._length != 0 && msg.episode_metrics._length != n_metrics) {
    return DropReason::kBadSize;
  }
  if (!std::isfinite(msg.wait_fraction)) return DropReason::kNonFinite;
  if (std::none_of(std::begin(kStatusRoles), std::end(kStatusRoles),
                   [&](const char* role) { return std::strcmp(role, msg.role) == 0; })) {
    return DropReason::kOutOfRange;
  }
  if (std::strcmp(msg.role, "worker") == 0 && msg.instance_id > streams::kMaxWorkerId) {
    return DropReason::kOutOfRange;
  }
  const uint64_t counts[] = {msg.env_steps,
                             msg.episodes,
                             msg.transitions_published,
                             msg.transitions_stored,
                             msg.transition_gaps,
                             msg.samples_served,
                             msg.updates,
                             msg.policy_version,
                             msg.queue_depth,
                             msg.write_timeouts,
                             msg.dropped_foreign_run,
                             msg.dropped_fingerprint_mismatch,
                             msg.dropped_bad_size,
                             msg.dropped_non_finite,
                             msg.dropped_bad_checksum,
                             msg.replay_size,
                             msg.insert_budget,
                             msg.policy_lag_p50,
                             msg.policy_lag_p90,
                             msg.policy_lag_max,
                             msg.dropped_out_of_range,
                             msg.dropped_over_limit,
                             msg.dropped_older_wire};
  for (const uint64_t c : counts) {
    if (c >= kMaxCount) return DropReason::kOutOfRange;
  }
  if (msg.wait_fraction < 0 || msg.wait_fraction > 1) return DropReason::kOutOfRange;
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_InsertBudget& msg, const RunIdentity& self) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (msg.budget >= kMaxCount) return DropReason::kOutOfRange;
  return DropReason::kNone;
}

DropReason validate(const cimarl_msg_WorkerProgress& msg, const RunIdentity& self,
                    uint32_t n_metrics) {
  if (const DropReason r = check_identity(msg.run_id, msg.fingerprint, self);
      r != DropReason::kNone) {
    return r;
  }
  if (msg.episode_metrics._length > 0 && msg.episode_metrics._buffer == nullptr) {
    return DropReason::kBadSize;
  }
  if (msg.episode_metrics._length != 0 && msg.episode_metrics._length != n_metrics) {
    return DropReason::kBadSize;
  }
  if (!std::isfinite(msg.episode_return)) return DropReason::kNonFinite;
  for (uint32_t i = 0; i < msg.episode_metrics._length; ++i) {
    if (!std::isfinite(msg.episode_metrics._buffer[i])) return DropReason::kNonFinite;
  }
  if (msg.worker_id > streams::kMaxWorkerId || msg.episodes >= kMaxCount ||
      msg.env_steps >= kMaxCount || msg.policy_version >= kMaxCount) {
    return DropReason::kOutOfRange;
  }
  return DropReason::kNone;
}

void DropCounter::count(DropReason reason, const std::string& detail) {
  if (reason == DropReason::kNone) return;
  if (counts_[static_cast<size_t>(reason)]++ == 0) {
    spdlog::warn("{}: dropping messages: {} ({}){}; further drops for this reason are counted only",
                 owner_, drop_reason_name(reason), detail,
                 reason == DropReason::kOlderWire
                     ? ": a peer of an older build (wire version " +
                           std::to_string(kWireVersion - 1) + ", this build's is " +
                           std::to_string(kWireVersion) + "): update it"
                     : std::string());
  }
}

uint64_t DropCounter::foreign() const {
  return count_of(DropReason::kForeignRun) + count_of(DropReason::kFingerprintMismatch) +
         count_of(DropReason::kOlderWire);
}

uint64_t DropCounter::malformed() const {
  return count_of(DropReason::kBadSize) + count_of(DropReason::kNonFinite) +
         count_of(DropReason::kBadChecksum) + count_of(DropReason::kOutOfRange);
}

uint64_t DropCounter::refused() const { return count_of(DropReason::kOverLimit); }

uint64_t DropCounter::total() const { return foreign() + malformed() + refused(); }

uint64_t SequenceTracker::observe(uint32_t worker_id, uint64_t sequence_number,
                                  uint64_t transitions, uint64_t policy_version) {
  if (!admits(worker_id)) return 0;
  auto [it, first_time] = workers_.try_emplace(worker_id);
  WorkerSequence& w = it->second;
  ++w.batches;
  w.transitions += transitions;
  w.policy_version = policy_version;
  if (!first_time && sequence_number == 0 && w.next_expected > 0) {
    ++restarts_;
    ++w.restarts;
    w.next_expected = 1;
    return 0;
  }
  if (sequence_number < w.next_expected) {
    ++repeats_;
    ++w.repeats;
    return 0;
  }
  const uint64_t missing = sequence_number - w.next_expected;
  gaps_ += missing;
  w.gaps += missing;
  w.next_expected = sequence_number + 1;
  return missing;
}

}  // namespace cimarl::dds
