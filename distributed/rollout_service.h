// The rollout worker role: steps rollout.envs environments (rollout.threads threads) with
// the latest actors, publishes transition batches tagged with worker id, sequence number
// and the acting policy version, swaps in new weights between steps, reports status.
// Runs in its own process (`cimarl worker`) or beside the other roles in one (tests).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "actor/rollout.h"
#include "common/dds/endpoint.h"
#include "common/dds/messages.h"
#include "common/dds/validation.h"
#include "common/tensorboard/event_writer.h"
#include "distributed/service_context.h"

namespace cimarl {

struct RolloutServiceOptions {
  uint32_t worker_id = 0;    // the same id across restarts (replay counts the restart)
  uint64_t incarnation = 0;  // restart count: a restarted worker draws other episodes
  // Pause while replay's insert budget is used up (replay.max_unserved_rounds).
  bool follow_insert_budget = true;
  std::string run_dir;  // TensorBoard events into <run_dir>/tb/worker<id>/; empty: no files
  // Episodes after which the worker stops stepping (it publishes what it holds and goes on
  // reporting its Status until stopped); -1: no limit. Episodes end a step at a time, so with
  // rollout.envs > 1 it may end up to envs - 1 over.
  int64_t max_episodes = -1;
};

struct RolloutCounters {
  uint64_t env_steps = 0, episodes = 0;
  uint64_t transitions_published = 0, messages_published = 0;
  uint64_t write_timeouts = 0;
  uint64_t policy_version = 0;  // of the actors acting now
  uint64_t weights_received = 0;
  bool has_weights = false;
  bool has_budget = false;     // an insert budget from replay has come
  uint64_t insert_budget = 0;  // the latest one
  double recent_return = 0;    // over the last 100 episodes
  std::vector<double>
      recent_metrics;  // the same episodes, per name of ServiceContext::metric_names
};

class RolloutService {
 public:
  RolloutService(const ServiceContext& ctx, const dds::Participant& participant,
                 const RolloutServiceOptions& options);
  ~RolloutService();

  // Steps and publishes until `stop`, then publishes what is pending.
  void run(const std::atomic<bool>& stop);
  // Takes new weights and insert budgets, then either steps the envs once or (no weights yet, no
  // replay, no budget) waits up to `wait`; a publish that timed out (back pressure) returns
  // at once, to be tried again on the next call. Returns true if it stepped.
  bool poll(std::chrono::nanoseconds wait, const std::atomic<bool>& stop);
  // Publishes the pending rows (at a stop); false if it gave up because of `stop`.
  bool flush(const std::atomic<bool>& stop);
  void publish_status();

  RolloutCounters counters() const;
  const dds::DropCounter& drops() const { return drops_; }

 private:
  void take_messages();
  void on_weights(const cimarl_msg_PolicyWeights& msg, const dds_sample_info_t& info);
  void on_budget(const cimarl_msg_InsertBudget& msg);
  void set_budget(uint64_t budget);
  void publish_progress();
  bool may_publish(uint32_t rows) const;
  // Means of each metric over the recent episodes into out[metric].
  void recent_metric_means(double* out) const;
  // max_attempts 0: retry timed-out writes until `stop`.
  bool publish_pending(const std::atomic<bool>& stop, int max_attempts);
  // The status counters as TensorBoard scalars at this worker's env steps, then a flush.
  void write_scalars();
  // At each weights version taken: its latency since the learner wrote it (source timestamp)
  // as weights/latency_ms at step = version, and the first time the seconds since start.
  void write_weights_scalars();

  ServiceContext ctx_;
  RolloutServiceOptions options_;
  std::unique_ptr<RolloutWorker> worker_;
  dds::Writer<cimarl_msg_TransitionBatch> transitions_writer_;
  dds::Reader<cimarl_msg_PolicyWeights> weights_reader_;
  // Control: replay's insert budget in, this process's progress out (the learner's schedule);
  // Status is telemetry only.
  dds::Reader<cimarl_msg_InsertBudget> budget_reader_;
  dds::Writer<cimarl_msg_WorkerProgress> progress_writer_;
  StatusPublisher status_;
  ReaderWaitSet waitset_;
  dds::DropCounter drops_;

  // Rows stepped and not yet published; each step writes its rows after the pending ones and
  // the TransitionBatch borrows them: no copy before serialisation.
  std::vector<float> pending_rows_;
  uint32_t pending_count_ = 0;
  uint64_t sequence_number_ = 0;
  uint64_t pending_version_ = 0;  // oldest acting version among the pending rows
  nn::Params next_weights_;
  uint64_t next_version_ = 0;
  int64_t next_sent_ns_ = 0;  // source timestamp of the weights waiting
  bool weights_waiting_ = false;

  bool has_budget_ = false;
  uint64_t budget_ = 0, published_at_budget_ = 0;

  uint64_t env_steps_ = 0, episodes_ = 0, published_ = 0, messages_ = 0, weights_received_ = 0;
  bool has_weights_ = false;
  // The last episodes (up to 100) of every env: returns, and metrics [episode][metric].
  std::vector<double> recent_return_, recent_metrics_;
  size_t recent_next_ = 0;
  std::vector<double> status_metrics_;  // their means, borrowed by the Status message
  double last_status_s_ = 0;
  std::unique_ptr<EventFileWriter> tensorboard_;
  double last_scalars_s_ = 0;
  uint64_t last_scalars_steps_ = 0;
  double started_s_ = 0;  // construction: participant and readers exist, discovery begins
};

}  // namespace cimarl
