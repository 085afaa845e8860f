// Checks on every received message before it is used: right run, right experiment,
// sizes consistent with the declared shapes, finite floats. Drops are counted by reason
// and each reason is logged once.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>

#include "common/dds/messages.h"
#include "common/transition.h"
#include "common/worker_sequence.h"
#include "idl/cimarl.h"

namespace cimarl::dds {

enum class DropReason {
  kNone = 0,             // accepted
  kForeignRun,           // run_id differs: another run on the same domain
  kFingerprintMismatch,  // same run id, different experiment shapes or algorithm
  kBadSize,              // declared sizes differ from the experiment or the sequence lengths
  kNonFinite,            // a NaN or infinity in a float field
  kBadChecksum,          // PolicyWeights.checksum is not crc32c of the params
  kOutOfRange,           // a value no honest sender makes: an action outside [0, 1], a
                         // terminal flag other than 0 or 1, a request larger than the limits
  kOverLimit,            // would grow a bounded table or queue past its limit (config limits.*)
  kOlderWire,            // same run and experiment, from a build of the previous wire version
};
constexpr size_t kDropReasonCount = 9;

// The version of the wire types (idl/cimarl.idl), hashed into every fingerprint from 2 on,
// so that peers of another version never take each other's messages. 1: builds before
// issue 20 (Status with dropped_malformed, dropped_foreign and policy_lag, no wire field in
// the fingerprint); 2: those fields gone, dropped_older_wire added; 3: control apart from
// telemetry (InsertBudget, WorkerProgress), Status without dropped_not_replay.
inline constexpr uint32_t kWireVersion = 3;

// Limits of one SampleRequest (the learner asks for prefetch_batches rounds of one batch per
// agent, batch_size transitions each; these are far above any config and bound the work one
// request can order from replay).
constexpr uint32_t kMaxRequestBatchSize = 65536;
constexpr uint32_t kMaxRequestBatches = 1024;
// Actions are probability vectors (Gumbel-softmax samples or one-hot), so each entry lies in
// [0, 1]; this much rounding is allowed either side.
constexpr float kActionRangeSlack = 1e-3f;
// Counts, sequence numbers and versions a message carries stay below this (2^48: 3 days of
// 10^9 per second), so that sums over many senders fit in 64 bits and doubles hold them exactly.
constexpr uint64_t kMaxCount = uint64_t{1} << 48;

const char* drop_reason_name(DropReason reason);  // "foreign_run", "bad_size", ...
// foreign_run, fingerprint_mismatch and older_wire count as "foreign"; over_limit as
// "refused" (well-formed, but not taken); the rest as "malformed".
bool is_foreign(DropReason reason);
bool is_refusal(DropReason reason);

// Who we are: messages of other runs or experiments are dropped.
struct RunIdentity {
  std::string run_id;
  uint64_t fingerprint = 0;
  // The fingerprint a build of the previous wire version sends for the same experiment
  // (refused as older_wire); 0: none.
  uint64_t older_wire_fingerprint = 0;
};

// Describes and hashes an experiment (FNV-1a 64 of describe_experiment's text, so equal on
// every machine). Two processes agree iff scenario, agents, sizes and algorithm agree.
struct ExperimentDescription {
  std::string scenario;
  uint32_t n_agents = 0;
  uint32_t obs_dim = 0;
  uint32_t act_dim = 0;
  std::string algorithm;
  uint32_t wire_version = kWireVersion;  // " wire=N" in the text from 2 on (1 had none)
};
std::string describe_experiment(const ExperimentDescription& experiment);
uint64_t experiment_fingerprint(const ExperimentDescription& experiment);
// The identity of a run of `experiment`: its fingerprint, and that of the previous wire
// version to refuse by name.
RunIdentity make_run_identity(const std::string& run_id, const ExperimentDescription& experiment);

// True if no float is NaN or infinite.
bool all_finite(const float* data, size_t n);

DropReason check_identity(const char* run_id, uint64_t fingerprint, const RunIdentity& self);
// Shape equal to `expected`, rows of count x expected.row_width() floats (the wire layout,
// common/transition.h), every float finite.
DropReason validate_block(const cimarl_msg_TransitionBlock& block,
                          const TransitionLayout& expected);

// For a block refused as kBadSize: "rows of W' floats: row format 1, from a build before
// per-agent episode ends; ..." when its rows have the width of the older row format, else "".
std::string block_size_detail(const cimarl_msg_TransitionBlock& block,
                              const TransitionLayout& expected);

// validate_block, and the values in range: at least one transition, every row's actions in
// [0, 1] and done, frozen and terminal entries 0 or 1, a worker id within streams::kMaxWorkerId
// (65,535), sequence number and policy version below kMaxCount.
DropReason validate(const cimarl_msg_TransitionBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected);
// Positive sizes, within kMaxRequestBatchSize and kMaxRequestBatches.
DropReason validate(const cimarl_msg_SampleRequest& msg, const RunIdentity& self);
// validate_block, and every row's done, frozen and terminal entries 0 or 1 (the learner uses the
// rows as they are).
DropReason validate(const cimarl_msg_SampleBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected);
// And exactly `batch_size` transitions (what the learner asked for).
DropReason validate(const cimarl_msg_SampleBatch& msg, const RunIdentity& self,
                    const TransitionLayout& expected, uint32_t batch_size);
// expected_num_params = 0 accepts any size; version below kMaxCount.
DropReason validate(const cimarl_msg_PolicyWeights& msg, const RunIdentity& self,
                    uint32_t expected_num_params);
// Role and experiment present; any role, any number of episode metrics (finite).
DropReason validate(const cimarl_msg_Status& msg, const RunIdentity& self);
// A Status of one of this run's roles: also episode_metrics empty or one value per name of
// the scenario's `n_metrics`, role one of kStatusRoles (a worker's instance id a worker id,
// at most streams::kMaxWorkerId), every count below kMaxCount, wait_fraction finite and in
// [0, 1].
DropReason validate(const cimarl_msg_Status& msg, const RunIdentity& self, uint32_t n_metrics);
// Budget below kMaxCount.
DropReason validate(const cimarl_msg_InsertBudget& msg, const RunIdentity& self);
// worker_id at most streams::kMaxWorkerId, counts below kMaxCount, episode_return and
// episode_metrics finite, episode_metrics empty or `n_metrics` long.
DropReason validate(const cimarl_msg_WorkerProgress& msg, const RunIdentity& self,
                    uint32_t n_metrics);
// The roles that publish a Status in a run.
constexpr const char* kStatusRoles[] = {"worker", "replay", "learner", "launcher"};

// Drop counters of one role; logs a warning the first time each reason occurs.
class DropCounter {
 public:
  explicit DropCounter(std::string owner) : owner_(std::move(owner)) {}
  // Counts `reason` (kNone is ignored); `detail` (topic, sender) goes into the one log line.
  void count(DropReason reason, const std::string& detail);
  uint64_t count_of(DropReason reason) const { return counts_[static_cast<size_t>(reason)]; }
  uint64_t foreign() const;    // foreign_run + fingerprint_mismatch + older_wire
  uint64_t malformed() const;  // bad_size + non_finite + bad_checksum + out_of_range
  uint64_t refused() const;    // over_limit
  uint64_t total() const;      // every reason

 private:
  std::string owner_;
  std::array<uint64_t, kDropReasonCount> counts_{};
};

// Per-worker sequence numbers of TransitionBatch: counts gaps (lost batches), repeats and
// restarts (a worker that comes back begins again at 0), in total and per worker, with what
// each worker's batches carried (replay reports them: replay_workers.json). Tracks at most
// `max_workers` worker ids: a new id beyond them is not admitted (the caller drops its batch,
// counted as over_limit), so the known workers' counts stay exact whatever a peer sends.
using cimarl::WorkerSequence;  // common/worker_sequence.h

class SequenceTracker {
 public:
  static constexpr size_t kDefaultMaxWorkers = 1024;
  explicit SequenceTracker(size_t max_workers = kDefaultMaxWorkers) : max_workers_(max_workers) {}

  // True if `worker_id` is tracked already or there is room for it.
  bool admits(uint32_t worker_id) const {
    return workers_.size() < max_workers_ || workers_.count(worker_id) > 0;
  }
  // Returns the number of batches missing before this one (0 when in order). `transitions`
  // and `policy_version` are what the batch carries (counted per worker). A worker that is
  // not admitted is ignored (returns 0, changes nothing).
  uint64_t observe(uint32_t worker_id, uint64_t sequence_number, uint64_t transitions = 0,
                   uint64_t policy_version = 0);
  size_t size() const { return workers_.size(); }  // workers tracked
  size_t max_workers() const { return max_workers_; }
  uint64_t gaps() const { return gaps_; }
  uint64_t repeats() const { return repeats_; }    // sequence at or below one already seen
  uint64_t restarts() const { return restarts_; }  // sequence 0 from a known worker

  // Per worker, and restoring them with the counters (replay snapshots, so that a restarted
  // replay counts only what was really lost). A restored table larger than max_workers is
  // kept whole (it was within the limit of the process that saved it), and admits no new id.
  const std::unordered_map<uint32_t, WorkerSequence>& workers() const { return workers_; }
  void restore(std::unordered_map<uint32_t, WorkerSequence> workers, uint64_t gaps,
               uint64_t repeats, uint64_t restarts) {
    workers_ = std::move(workers);
    gaps_ = gaps;
    repeats_ = repeats;
    restarts_ = restarts;
  }

 private:
  size_t max_workers_;
  std::unordered_map<uint32_t, WorkerSequence> workers_;
  uint64_t gaps_ = 0, repeats_ = 0, restarts_ = 0;
};

}  // namespace cimarl::dds
