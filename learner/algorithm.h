// The algorithm interface: what the trainer, the learner role and the tests drive.
// An algorithm owns its networks; it consumes sampled batches and produces a PolicySet
// (the actors) with a version.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/transition.h"
#include "learner/proto/checkpoint.pb.h"
#include "nn/policy.h"

namespace cimarl {

// A named scalar reported after each update round (losses, intrinsic rewards, weights).
struct Metric {
  std::string name;
  double value = 0;
};

// Optimiser steps that met a non-finite value, over every network, since the process started
// (learner/nonfinite_counter.h counts them per network).
struct NonFiniteTotals {
  uint64_t losses = 0;     // steps whose loss was NaN or infinite
  uint64_t gradients = 0;  // steps refused for a non-finite gradient
  uint64_t weights = 0;    // steps refused because they would have made weights non-finite

  NonFiniteTotals& operator+=(const NonFiniteTotals& o) {
    losses += o.losses;
    gradients += o.gradients;
    weights += o.weights;
    return *this;
  }
};

class Algorithm {
 public:
  virtual ~Algorithm() = default;

  virtual std::string name() const = 0;
  virtual const TransitionLayout& layout() const = 0;
  virtual int batch_size() const = 0;
  // Batches one round consumes (one per agent for the MADDPG family).
  virtual int batches_per_round() const = 0;

  // The current actors; version() is bumped by every update round.
  virtual const PolicySet& policy() const = 0;

  // One update round. batches[k] points to batch_size() rows (row-major, layout().row_width()
  // floats each) for the k-th batch of the round.
  virtual void update_round(const float* const* batches) = 0;
  virtual int64_t updates() const = 0;

  // Metrics of the last round, in a fixed order with fixed names.
  virtual const std::vector<Metric>& metrics() const = 0;
  // Steps skipped (or losses met) for non-finite values so far; also in metrics() as
  // "nonfinite/*" and "<network>/nonfinite_steps".
  virtual NonFiniteTotals nonfinite() const = 0;

  virtual void save(proto::LearnerState* out) const = 0;
  // Throws std::runtime_error when the state does not fit this algorithm's shapes.
  virtual void load(const proto::LearnerState& in) = 0;
};

// Makes the algorithm cfg.algorithm() for the given transition layout (algorithm_factory.cc;
// the names and what other roles know of each: common/algorithm_info.h).
std::unique_ptr<Algorithm> make_algorithm(const config::ExperimentConfig& cfg,
                                          const TransitionLayout& layout);

}  // namespace cimarl
