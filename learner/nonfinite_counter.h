// Non-finite losses, gradients and weights met by the learner's optimiser steps, counted per
// network (its checkpoint name, "agent0/actor", "rnd/global"): a step that meets one is
// skipped (nn::Adam refuses it, the last good weights stay), the first per network is
// logged with its name, and the counts go into the algorithm's metrics (metrics.csv,
// TensorBoard), the learner's Status (status.jsonl) and so the report.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "learner/algorithm.h"
#include "nn/optim.h"

namespace cimarl {

class NonFiniteCounter {
 public:
  NonFiniteCounter() = default;
  NonFiniteCounter(NonFiniteCounter&&) = default;
  NonFiniteCounter& operator=(NonFiniteCounter&&) = default;

  // Registers a network by name (construction only); returns the slot to record under.
  int add(std::string network);

  // Counts what one step of the network in `slot` met: `loss` (NaN/inf counted; pass 0 for a
  // step without one) and the optimiser's outcome. Distinct slots may record concurrently.
  // Logs a network's first non-finite step (warning naming the network and what it was).
  void record(int slot, double loss, nn::StepOutcome outcome);

  // Steps of the network in `slot` that were skipped (gradient or weights non-finite).
  uint64_t skipped(int slot) const;
  NonFiniteTotals totals() const;
  const std::string& name(int slot) const { return names_[static_cast<size_t>(slot)]; }
  int size() const { return static_cast<int>(names_.size()); }

  // "<network>/nonfinite_steps" per network (skipped steps), then "nonfinite/losses",
  // "nonfinite/gradients", "nonfinite/weights" when `with_totals`.
  void append_metrics(std::vector<Metric>& out, bool with_totals) const;
  // The totals alone as metrics ("nonfinite/losses", ...).
  static void append_totals(std::vector<Metric>& out, const NonFiniteTotals& totals);

 private:
  struct Counts {
    std::atomic<uint64_t> losses{0}, gradients{0}, weights{0};
    std::atomic<bool> logged{false};
  };
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<Counts>> counts_;
};

}  // namespace cimarl
