// The replay service: stores the transitions workers publish, answers the learner's sample
// requests under a samples-per-insert rate limit, snapshots itself to disk and restores on
// start. Runs in its own process (`cimarl replay`) or beside the other roles in one (tests).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/dds/endpoint.h"
#include "common/dds/validation.h"
#include "common/random.h"
#include "distributed/service_context.h"
#include "replay/rate_limiter.h"
#include "replay/replay_buffer.h"
#include "replay/request_queue.h"

namespace cimarl {

struct ReplayServiceOptions {
  std::string run_dir;  // snapshot at <run_dir>/replay_service.snapshot; empty: none
  bool restore = true;  // restore the snapshot on start when there is one
  uint64_t instance_id = 0;
};

struct ReplayCounters {
  uint64_t transitions_stored = 0;    // ever added (restored snapshot included)
  uint64_t transitions_restored = 0;  // what the snapshot held at start
  uint64_t transition_gaps = 0;       // batches missing in the workers' sequences
  uint64_t repeats = 0, worker_restarts = 0;
  uint64_t batches_served = 0;
  uint64_t samples_served = 0;  // transitions in served batches
  uint64_t requests = 0;
  uint64_t size = 0;
  uint64_t insert_budget = 0;
  uint64_t snapshots = 0;
  // Sizes of what peers fill (bounded by config limits.*).
  uint64_t pending_requests = 0;  // sample requests waiting
  uint64_t request_learners = 0;  // learner ids among them
  uint64_t tracked_workers = 0;   // worker ids of the SequenceTracker
};

class ReplayService {
 public:
  ReplayService(const ServiceContext& ctx, const dds::Participant& participant,
                ReplayServiceOptions options);
  ~ReplayService();

  // Polls until `stop`; snapshots every replay.snapshot_period_s and once at the end.
  void run(const std::atomic<bool>& stop);
  // Waits up to `wait` for a message, then takes all transitions and requests and serves
  // what the rate limiter allows; returns early, with messages left, when a status is due
  // (a stream that never pauses must not starve the heartbeat). Returns the messages handled.
  size_t poll(std::chrono::nanoseconds wait);
  void snapshot();
  void publish_status();

  ReplayCounters counters() const;
  const dds::DropCounter& drops() const { return drops_; }
  const ReplayBuffer& buffer() const { return buffer_; }  // the stored rows
  std::string snapshot_path() const;
  // <run_dir>/replay_workers.json: per worker batches, transitions, gaps, repeats, restarts
  // stored (SequenceTracker), rewritten every second and at the stop.
  std::string worker_report_path() const;
  void write_worker_report();

 private:
  void restore_snapshot();
  void on_transitions(const cimarl_msg_TransitionBatch& msg);
  void on_request(const cimarl_msg_SampleRequest& msg);
  void serve();
  uint64_t batches_allowed() const;  // by the rate limiter, for what is stored now
  uint64_t compute_insert_budget() const;
  // The insert budget on cimarl/insert_budget (control; Status carries a copy for launch).
  void publish_budget();

  ServiceContext ctx_;
  ReplayServiceOptions options_;
  dds::Reader<cimarl_msg_TransitionBatch> transitions_reader_;
  dds::Reader<cimarl_msg_SampleRequest> requests_reader_;
  dds::Writer<cimarl_msg_SampleBatch> batches_writer_;
  dds::Writer<cimarl_msg_InsertBudget> budget_writer_;
  StatusPublisher status_;
  ReaderWaitSet waitset_;
  ReplayBuffer buffer_;
  RateLimiter limiter_;
  Rng sample_rng_;
  dds::DropCounter drops_{"replay"};
  dds::SequenceTracker sequences_;
  RequestQueue pending_;
  std::vector<float> batch_rows_;  // one served batch, gathered; the SampleBatch borrows it
  std::vector<int64_t> indices_;
  uint64_t transitions_restored_ = 0;
  uint64_t batches_served_ = 0, samples_served_ = 0, requests_ = 0, snapshots_ = 0;
  uint64_t batches_credit_offset_ = 0;  // batches the limiter allowed before a restore
  uint64_t dropped_requests_ = 0;
  double last_snapshot_s_ = 0;
  double last_budget_s_ = 0;
  double last_status_s_ = 0;
  double last_worker_report_s_ = 0;
};

}  // namespace cimarl
