// One driver of an algorithm, for `cimarl train` (driver/trainer.h: rollout and replay in
// the same process) and the learner role of `cimarl launch` (distributed/learner_service.h:
// batches and episode counts over DDS), as Acme has one learner node for local and
// distributed runs. It holds the algorithm, the rate limiter (warm-up and update schedule,
// replay/rate_limiter.h), the schedules in episodes of the CSV lines, the periodic
// evaluations (learner/periodic_eval.h) and the checkpoints, and writes metrics.csv,
// TensorBoard's tb/<role>/ and the checkpoint files; a resumed run picks its schedules up
// after the checkpoint's episode count. Where batches and episodes come from is the caller's.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/tensorboard/event_writer.h"
#include "common/transition.h"
#include "learner/algorithm.h"
#include "learner/metrics_csv.h"
#include "learner/periodic_eval.h"
#include "learner/proto/checkpoint.pb.h"
#include "replay/rate_limiter.h"
#include "sim/env.h"

namespace cimarl {

struct TrainingDriverOptions {
  std::string run_dir;           // metrics.csv, tb/<tensorboard_role>/, checkpoints/
  std::string tensorboard_role;  // "train" (cimarl train), "learner" (cimarl launch)
  sim::MakeEnvFn make_env;       // the periodic evaluations' envs; empty: sim::make_env
};

class TrainingDriver {
 public:
  // Checkpoints a run keeps (the newest by episode count).
  static constexpr int kKeepCheckpoints = 3;

  // `metric_names`: the scenario's; `episode_length`: its, for the default warm-up.
  TrainingDriver(const config::ExperimentConfig& cfg, const TransitionLayout& layout,
                 const std::vector<std::string>& metric_names, int episode_length,
                 TrainingDriverOptions options);
  ~TrainingDriver();

  Algorithm& algorithm() { return *algorithm_; }
  const Algorithm& algorithm() const { return *algorithm_; }
  const RateLimiter& rate_limiter() const { return limiter_; }
  const config::ExperimentConfig& config() const { return cfg_; }
  const std::string& run_dir() const { return options_.run_dir; }

  // A run resumed from `ckpt`: the algorithm's state, and the next CSV line, checkpoint and
  // evaluation at the next multiple of their periods after ckpt.episodes().
  void resume(const proto::Checkpoint& ckpt);

  // One update round: train.updates_per_round updates, update u on the algorithm's
  // batches_per_round() batches that batches(u) points to.
  void update_round(const std::function<const float* const*(int update)>& batches);

  // metrics.csv (appended to; the header only when new) and a new TensorBoard event file,
  // each unless open already.
  void open_files();
  // TensorBoard's events all on disk, or throws naming the file; the writer is closed.
  void close_tensorboard();
  EventFileWriter* tensorboard() { return tensorboard_.get(); }

  // The algorithm's metrics, then eval/* (and eval2/*) when evaluating during training.
  std::vector<Metric> csv_columns() const;

  // True if maybe_evaluate(episodes) would evaluate.
  bool evaluation_due(int64_t episodes) const { return periodic_eval_->due(episodes); }
  // Evaluates the current policy on every evaluation schedule that `episodes` reached.
  void maybe_evaluate(int64_t episodes);

  // True, and the schedule moved past `episodes`, when a CSV line is due at `episodes`.
  bool take_log_due(int64_t episodes);
  // The CSV line of `s` (with csv_columns()) and the same as TensorBoard scalars at
  // s.env_steps: train/return, train/<metric>, the algorithm's metrics, evaluations new since
  // the last line, then `extra`. Each only when its file is open.
  void log(const EpisodeSummary& s, std::vector<Scalar> extra = {});

  // True, and the schedule moved past `episodes`, when a checkpoint is due at `episodes`.
  bool take_checkpoint_due(int64_t episodes);
  // What every checkpoint carries: format, config, scenario, algorithm, the counts, the
  // algorithm's state. The caller adds its own (rollout state, workers' progress).
  proto::Checkpoint checkpoint(int64_t episodes, int64_t env_steps) const;
  // Writes `c` as checkpoints/ckpt-<c.episodes()>.pb and keeps the kKeepCheckpoints newest
  // up to it (checkpoints past it are not this run's line).
  void save_checkpoint(const proto::Checkpoint& c);

 private:
  config::ExperimentConfig cfg_;
  TrainingDriverOptions options_;
  std::vector<std::string> metric_names_;
  std::unique_ptr<Algorithm> algorithm_;
  RateLimiter limiter_;
  std::unique_ptr<PeriodicEval> periodic_eval_;
  int64_t next_log_ = 0, next_checkpoint_ = 0;
  std::unique_ptr<MetricsCsv> csv_;
  std::unique_ptr<EventFileWriter> tensorboard_;
};

}  // namespace cimarl
