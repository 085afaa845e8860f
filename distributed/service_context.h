// What every distributed role (replay, learner, rollout worker, launcher) derives from the
// experiment configuration: who it is on the wire (run id, fingerprint), the transition
// layout (the rows of common/transition.h, on the wire as they are), the update schedule;
// plus the pieces they share (the Status heartbeat, waiting on several readers at once).
#pragma once

#include <chrono>
#include <cstdint>
#include <iterator>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "common/dds/endpoint.h"
#include "common/dds/messages.h"
#include "common/dds/validation.h"
#include "common/proto/config.pb.h"
#include "common/transition.h"

namespace cimarl {

struct ServiceContext {
  config::ExperimentConfig cfg;  // dds.run_id is set
  dds::RunIdentity identity;
  dds::ExperimentDescription experiment;
  std::string experiment_text;  // describe_experiment(experiment), carried in Status
  TransitionLayout layout;
  int episode_length = 0;
  int batches_per_round = 0;  // the algorithm's, times train.updates_per_round
  int64_t warmup = 0;         // transitions in replay before the first round
  std::vector<std::string> metric_names;
};

// Throws std::invalid_argument when dds.run_id is empty or a service field is out of range.
ServiceContext make_service_context(const config::ExperimentConfig& cfg);

// A run id unique on this host and time, and not guessable from them
// ("<algo>-<yyyymmdd-hhmmss>-<pid>-<16 hex digits from getrandom>").
std::string generate_run_id(const config::ExperimentConfig& cfg);

// The options of a role's reader of `kind`: its resource limits from the config's limits.*
// (transitions_reader_samples, requests_reader_samples, batches_reader_samples,
// status_reader_instances).
dds::EndpointOptions reader_options(const config::ExperimentConfig& cfg, dds::TopicKind kind);

// Seconds on the monotonic clock since an arbitrary origin.
double monotonic_seconds();

// Validates a received Status against the run (identity, metric count); counts a refusal
// in `drops`, naming the topic and the sender's role, and returns false for it.
bool accept_status(const ServiceContext& ctx, const cimarl_msg_Status& msg,
                   dds::DropCounter& drops);

// Each drop reason and the Status field that carries its count (launch sums them by name,
// dds::drop_reason_name, into status.jsonl's `dropped`).
struct StatusDropField {
  dds::DropReason reason;
  uint64_t cimarl_msg_Status::*count;
};
inline constexpr StatusDropField kStatusDropFields[] = {
    {dds::DropReason::kForeignRun, &cimarl_msg_Status::dropped_foreign_run},
    {dds::DropReason::kFingerprintMismatch, &cimarl_msg_Status::dropped_fingerprint_mismatch},
    {dds::DropReason::kBadSize, &cimarl_msg_Status::dropped_bad_size},
    {dds::DropReason::kNonFinite, &cimarl_msg_Status::dropped_non_finite},
    {dds::DropReason::kBadChecksum, &cimarl_msg_Status::dropped_bad_checksum},
    {dds::DropReason::kOutOfRange, &cimarl_msg_Status::dropped_out_of_range},
    {dds::DropReason::kOverLimit, &cimarl_msg_Status::dropped_over_limit},
    {dds::DropReason::kOlderWire, &cimarl_msg_Status::dropped_older_wire},
};
static_assert(std::size(kStatusDropFields) + 1 == dds::kDropReasonCount,
              "every drop reason but kNone has its Status field");

// Copies the counts of `drops` into the drop fields of a Status.
void fill_drops(const dds::DropCounter& drops, cimarl_msg_Status& status);
// Every drop a Status counts: the sum of its drop fields.
uint64_t total_drops(const cimarl_msg_Status& status);

// One role's Status heartbeat (topic cimarl/status, keyed by role and instance id).
class StatusPublisher {
 public:
  StatusPublisher(const ServiceContext& ctx, const dds::Participant& participant, std::string role,
                  uint64_t instance_id);
  // The counters to send: fill them, then publish().
  cimarl_msg_Status& message() { return msg_; }
  void publish();
  // publish() if `period_s` passed since the last one; true if it published.
  bool publish_every(double period_s);
  // Status.busy set (published at once) or cleared (sent with the next publish()): launch's
  // watchdog allows --busy-timeout instead of --hang-timeout while the last status it
  // received says busy.
  void set_busy(bool busy);

 private:
  dds::Writer<cimarl_msg_Status> writer_;
  std::string run_id_, experiment_text_, role_;
  cimarl_msg_Status msg_{};
  double last_publish_s_ = -1e9;
};

// Marks a role busy (StatusPublisher::set_busy) for the life of the scope, if `busy`.
class BusyScope {
 public:
  explicit BusyScope(StatusPublisher& status, bool busy = true)
      : status_(busy ? &status : nullptr) {
    if (status_ != nullptr) status_->set_busy(true);
  }
  ~BusyScope() {
    if (status_ != nullptr) status_->set_busy(false);
  }
  BusyScope(const BusyScope&) = delete;
  BusyScope& operator=(const BusyScope&) = delete;

 private:
  StatusPublisher* status_;
};

// Waits on the read conditions of several readers at once (one waitset, no spinning).
class ReaderWaitSet {
 public:
  explicit ReaderWaitSet(const dds::Participant& participant);
  ~ReaderWaitSet();
  ReaderWaitSet(const ReaderWaitSet&) = delete;
  ReaderWaitSet& operator=(const ReaderWaitSet&) = delete;

  void attach(const dds::ReaderBase& reader);
  // True if some attached reader has data; false on timeout.
  bool wait(std::chrono::nanoseconds timeout);

 private:
  dds_entity_t waitset_ = 0;
  std::vector<dds_entity_t> conditions_;
};

// Total writers ever matched by `reader` (grows when a new peer process appears).
uint32_t total_matched_writers(const dds::ReaderBase& reader);

// Percentiles of a sample of non-negative integers (sorted copy; fine for ~1000 values).
struct LagSummary {
  uint64_t p50 = 0, p90 = 0, max = 0;
};
LagSummary summarize_lags(std::vector<uint64_t> lags);

}  // namespace cimarl
