// The paper's protocol during training (train.eval_every_episodes, eval_during_episodes):
// every N training episodes the current policy is evaluated without exploration on fixed
// test streams; the metrics CSV carries the last result as eval/episode, eval/<metric>,
// eval/return. Shared by `cimarl train` (Trainer) and the learner role of `cimarl launch`.
#pragma once

#include <cstdint>
#include <vector>

#include "common/proto/config.pb.h"
#include "learner/algorithm.h"
#include "nn/mlp.h"
#include "sim/env.h"

namespace cimarl {

class PeriodicEval {
 public:
  // `metric_names`: the scenario's; `make_env`: empty means sim::make_env.
  PeriodicEval(const config::ExperimentConfig& cfg, const std::vector<std::string>& metric_names,
               sim::MakeEnvFn make_env = {});

  bool enabled() const { return every_ > 0; }
  // A run resumed at `episodes`: the next evaluation is at the next multiple of N after it.
  void resume_at(int64_t episodes);
  // True if maybe_run(episodes, ...) would evaluate.
  bool due(int64_t episodes) const { return every_ > 0 && episodes >= next_; }
  // Evaluates `policy_block` when `episodes` reached the next multiple of N; true if it did.
  bool maybe_run(int64_t episodes, const nn::Params& policy_block);
  // eval/episode, eval/<metric>..., eval/return: the last evaluation (0 before the first);
  // empty when not enabled.
  const std::vector<Metric>& columns() const { return columns_; }
  // The seed of the test episodes: the same at every evaluation of a run, apart from the
  // training streams and from the final evaluation's default seed.
  static uint64_t seed_of(const config::ExperimentConfig& cfg);

 private:
  config::ExperimentConfig cfg_;
  sim::MakeEnvFn make_env_;
  int64_t every_ = 0, next_ = 0;
  std::vector<Metric> columns_;
};

}  // namespace cimarl
