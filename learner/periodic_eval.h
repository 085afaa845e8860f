// The paper's protocol during training (train.eval_every_episodes, eval_during_episodes):
// every N training episodes the current policy is evaluated without exploration on fixed
// test streams; the metrics CSV carries the last result as eval/episode, eval/<metric>,
// eval/return. A second schedule (train.eval2_every_episodes, eval2_episodes, eval2_seed)
// writes eval2/episode, eval2/<metric>, eval2/return after them. Shared by `cimarl train`
// (Trainer) and the learner role of `cimarl launch`.
#pragma once

#include <cstdint>
#include <string>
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

  bool enabled() const { return !schedules_.empty(); }
  // A run resumed at `episodes`: the next evaluation of each schedule is at the next
  // multiple of its period after it.
  void resume_at(int64_t episodes);
  // True if maybe_run(episodes, ...) would evaluate.
  bool due(int64_t episodes) const {
    for (const Schedule& s : schedules_) {
      if (episodes >= s.next) return true;
    }
    return false;
  }
  // Evaluates `policy_block` for every schedule whose next multiple `episodes` reached;
  // true if one did.
  bool maybe_run(int64_t episodes, const nn::Params& policy_block);
  // eval/episode, eval/<metric>..., eval/return, then the same under eval2/: the last
  // evaluation of each enabled schedule (0 before its first); empty when none is enabled.
  const std::vector<Metric>& columns() const { return columns_; }
  // The columns of the schedules that evaluated since the last call (for TensorBoard,
  // which gets a point only when there is a new value); clears them.
  std::vector<Metric> take_fresh();
  // The seed of the test episodes: the same at every evaluation of a run, apart from the
  // training streams and from the final evaluation's default seed.
  static uint64_t seed_of(const config::ExperimentConfig& cfg);

 private:
  struct Schedule {
    int64_t every = 0, next = 0;
    int episodes = 0;
    uint64_t seed = 0;
    size_t first_column = 0;  // eval/episode of this schedule in columns_
    bool fresh = false;
  };
  void add_schedule(const std::string& prefix, int64_t every, int episodes, uint64_t seed,
                    const std::vector<std::string>& metric_names);

  config::ExperimentConfig cfg_;
  sim::MakeEnvFn make_env_;
  std::vector<Schedule> schedules_;
  size_t columns_per_schedule_ = 0;
  std::vector<Metric> columns_;
};

}  // namespace cimarl
