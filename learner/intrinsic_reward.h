// What an actor-critic algorithm takes from a curiosity component (docs/spec/algorithms.md,
// "Curiosity as a module"): per update round, one intrinsic reward per sampled batch, with
// its own state for checkpoints and its own metrics. Curiosity (RND + GCAM) is the one the
// configs use; tests plug in a fixed reward to check what the critics do with it.
#pragma once

#include <vector>

#include "common/thread_pool.h"
#include "learner/algorithm.h"
#include "learner/proto/checkpoint.pb.h"

namespace cimarl {

class IntrinsicReward {
 public:
  virtual ~IntrinsicReward() = default;

  // Computes the rewards of this round. batches[k] is the batch drawn for agent k
  // (algorithms that share one batch pass it for every k); `pool` may run agents in parallel.
  virtual void compute(const float* const* batches, ThreadPool& pool) = 0;
  // Agent k's reward over its batch (batch_size floats), valid after compute().
  virtual const float* reward(int agent) const = 0;

  virtual void append_metrics(std::vector<Metric>& out) const = 0;
  // Its optimiser steps that met non-finite values (none for a fixed reward).
  virtual NonFiniteTotals nonfinite() const { return {}; }
  virtual void save(proto::LearnerState* out) const = 0;
  virtual void load(const proto::LearnerState& in) = 0;
};

}  // namespace cimarl
