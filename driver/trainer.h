// Single-process training: a RolloutWorker feeding a ReplayBuffer feeding the algorithm of a
// TrainingDriver (driver/training_driver.h: the schedule of docs/spec/algorithms.md, one update
// round per steps_per_update env steps after warm-up, by replay/rate_limiter.h; metrics to CSV and
// TensorBoard tb/train/, checkpoints), with exact resume.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "actor/rollout.h"
#include "common/proto/config.pb.h"
#include "driver/training_driver.h"
#include "learner/algorithm.h"
#include "learner/metrics_csv.h"
#include "learner/proto/checkpoint.pb.h"
#include "replay/replay_buffer.h"

namespace cimarl {

struct TrainerOptions {
  std::string run_dir;                      // created if missing
  bool progress = true;                     // live progress line on stderr
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to stop at the next boundary
  bool write_files = true;  // false: no CSV, TensorBoard events, checkpoints or snapshot (tests)
  sim::MakeEnvFn make_env;  // empty: sim::make_env (tests give their own env)
};

class Trainer {
 public:
  // A new run.
  Trainer(const config::ExperimentConfig& cfg, TrainerOptions options);
  // Resumes from `ckpt` (and the replay snapshot beside it when it matches).
  Trainer(const proto::Checkpoint& ckpt, const config::ExperimentConfig& cfg,
          TrainerOptions options);
  ~Trainer();

  // Trains until `total_episodes` episodes are done, or a stop is requested. Episodes are
  // counted as each env ends one: logging, checkpoints and the stop are looked at after
  // every step in which some episode ended (all envs at once in the particle tasks).
  // Writes a checkpoint (and replay snapshot) at the end.
  void run(int64_t total_episodes);

  // Trains exactly until the next update round has been done (tests of resume).
  void run_until_updates(int64_t updates);
  // One update round (train.updates_per_round updates) now, on the replay as it is, without
  // stepping the envs; the worker takes the new policy (tests of resume mid-episode).
  void update_round();

  const Algorithm& algorithm() const { return driver_->algorithm(); }
  const ReplayBuffer& replay() const { return *replay_; }
  int64_t episodes() const { return episodes_; }
  int64_t env_steps() const { return env_steps_; }
  const config::ExperimentConfig& config() const { return cfg_; }

  proto::Checkpoint make_checkpoint() const;
  // Writes the checkpoint for the current episode count (+ replay snapshot if asked). Envs
  // in the middle of an episode begin it again when the run resumes.
  void save(bool with_replay);
  const RolloutWorker& worker() const { return *worker_; }

 private:
  void init(const config::ExperimentConfig& cfg);
  void step_once();
  void maybe_update();
  // The CSV line (and TensorBoard row, with the throughput since the last) of the episodes
  // since the last line.
  void log_metrics();
  // system/ scalars of the TensorBoard row of `s`: the throughput since the last row.
  std::vector<Scalar> system_scalars(const EpisodeSummary& s);
  void print_progress(bool final_line);

  config::ExperimentConfig cfg_;
  TrainerOptions opt_;
  std::unique_ptr<RolloutWorker> worker_;
  std::unique_ptr<ReplayBuffer> replay_;
  std::unique_ptr<TrainingDriver> driver_;
  Rng sample_rng_;
  int64_t episodes_ = 0, env_steps_ = 0, steps_since_update_ = 0;
  std::vector<float> rows_;
  std::vector<std::vector<float>> batches_;
  std::vector<const float*> batch_ptrs_;
  std::vector<int64_t> indices_;
  // Episode summaries since the last CSV line (per metric of the scenario) and over a
  // recent window for progress (the train.progress_metric).
  double sum_return_ = 0;
  std::vector<double> sum_metrics_;
  int64_t logged_episodes_ = 0;
  double recent_return_ = 0, recent_metric_ = 0;
  int progress_metric_ = -1;  // index in the scenario's metric names; -1: none
  double last_row_s_ = 0;
  int64_t last_row_steps_ = 0, last_row_updates_ = 0;
  std::chrono::steady_clock::time_point start_, last_progress_;
  int64_t progress_steps_ = 0, progress_updates_ = 0;
};

}  // namespace cimarl
