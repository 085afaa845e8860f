// The learner role: asks replay for sample batches ahead of need, runs update rounds,
// publishes the actors' weights with their version after every round, checkpoints (the
// files of `cimarl train`, so `cimarl eval RUN_DIR` works) and resumes from the latest one.
// Runs in its own process (`cimarl learner`) or beside the other roles in one (tests).
// The algorithm, its schedules, files and resume are a TrainingDriver's
// (driver/training_driver.h), as in `cimarl train`, on the episode count the workers report
// (cimarl/worker_progress).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "common/dds/endpoint.h"
#include "common/dds/validation.h"
#include "distributed/service_context.h"
#include "driver/training_driver.h"
#include "learner/algorithm.h"
#include "learner/proto/checkpoint.pb.h"

namespace cimarl {

struct LearnerServiceOptions {
  // checkpoints, metrics.csv, learner_resume.json, tb/learner/; empty: no files
  std::string run_dir;
  bool resume = true;       // resume from the latest good checkpoint in run_dir
  uint32_t learner_id = 0;  // tells this learner's batches apart; 0: the process id
  uint64_t instance_id = 0;
  // Re-send requests when nothing arrived for this long (a replay that lost them).
  std::chrono::milliseconds resend_after{5000};
};

struct LearnerCounters {
  int64_t updates = 0;
  uint64_t policy_version = 0;
  uint64_t batches_received = 0;  // used for updates
  uint64_t batches_ignored = 0;   // another learner's, or no room
  uint64_t requests_sent = 0, resends = 0, weights_published = 0, checkpoints = 0;
  int64_t episodes = 0, env_steps = 0;  // summed over the workers' reports
  double wait_s = 0;                    // waiting for batches since the first round
  double active_s = 0;                  // time since the first round
  LagSummary lag;
  int64_t resumed_updates = -1;  // -1: started fresh
  uint64_t resumed_version = 0;
  uint64_t worker_reports = 0;  // worker processes in its table (limits.max_worker_reports)
};

class LearnerService {
 public:
  LearnerService(const ServiceContext& ctx, const dds::Participant& participant,
                 LearnerServiceOptions options);
  ~LearnerService();

  // Publishes the current weights, then polls until `stop`; checkpoints at the end.
  void run(const std::atomic<bool>& stop);
  // One pass: keeps requests ahead of need, takes batches and statuses (waiting up to `wait`
  // when no round is ready), runs every round that is ready. Returns rounds done.
  int poll(std::chrono::nanoseconds wait);
  void publish_weights();
  void checkpoint();
  void publish_status();

  LearnerCounters counters() const;
  const Algorithm& algorithm() const { return driver_.algorithm(); }
  // The rows of the batch received last (train.batch_size rows of the transition layout), as
  // the updates read them; null before the first batch.
  const float* latest_batch() const;
  const dds::DropCounter& drops() const { return drops_; }

 private:
  struct WorkerReport {
    int64_t episodes = 0, env_steps = 0;
    double episode_return = 0;
    std::vector<double> metrics;  // per name of ServiceContext::metric_names; empty: none yet
  };
  void resume_from_checkpoint();
  void ensure_requests();
  void on_batch(const cimarl_msg_SampleBatch& msg);
  void on_status(const cimarl_msg_Status& msg);
  void on_progress(const cimarl_msg_WorkerProgress& msg);
  void update_round();
  void log_metrics();
  // The status counters as TensorBoard system/ scalars (tb/learner/), then a flush.
  void write_system_scalars(const LearnerCounters& c);
  void maybe_checkpoint();
  int64_t total_episodes() const;
  int64_t total_env_steps() const;

  ServiceContext ctx_;
  LearnerServiceOptions options_;
  TrainingDriver driver_;
  dds::Writer<cimarl_msg_SampleRequest> requests_writer_;
  dds::Reader<cimarl_msg_SampleBatch> batches_reader_;
  dds::Writer<cimarl_msg_PolicyWeights> weights_writer_;
  dds::Reader<cimarl_msg_Status> status_reader_;            // replay's (telemetry for its own)
  dds::Reader<cimarl_msg_WorkerProgress> progress_reader_;  // the workers' (control)
  StatusPublisher status_;
  ReaderWaitSet waitset_;
  dds::DropCounter drops_{"learner"};

  // Received batches, a ring of slots of batch_size rows.
  std::vector<std::vector<float>> slots_;
  size_t ready_head_ = 0, ready_count_ = 0;
  std::vector<const float*> round_ptrs_;
  uint64_t outstanding_ = 0;  // batches requested and not yet received
  uint64_t next_request_id_ = 1;
  uint32_t seen_replay_readers_ = 0;  // total readers ever matched by the request writer
  double last_batch_s_ = 0;

  std::map<std::pair<uint64_t, int64_t>, WorkerReport> workers_;  // (worker id, pid)
  std::vector<uint64_t> lags_;
  size_t lag_next_ = 0;

  uint64_t batches_received_ = 0, batches_ignored_ = 0, requests_sent_ = 0, resends_ = 0;
  uint64_t weights_published_ = 0, checkpoints_ = 0;
  int64_t resumed_updates_ = -1;
  uint64_t resumed_version_ = 0;
  double first_round_s_ = -1, wait_s_ = 0;
  double start_s_ = 0, last_checkpoint_s_ = 0, last_status_s_ = 0;
  double last_scalars_s_ = 0;
  int64_t last_scalars_steps_ = 0, last_scalars_updates_ = 0;
  uint64_t replay_size_ = 0, replay_dropped_ = 0;  // from replay's latest Status
};

}  // namespace cimarl
