#include "learner/nonfinite_counter.h"

#include <cmath>

#include <spdlog/spdlog.h>

namespace cimarl {

int NonFiniteCounter::add(std::string network) {
  names_.push_back(std::move(network));
  counts_.push_back(std::make_unique<Counts>());
  return static_cast<int>(names_.size()) - 1;
}

void NonFiniteCounter::record(int slot, double loss, nn::StepOutcome outcome) {
  Counts& c = *counts_[static_cast<size_t>(slot)];
  const bool bad_loss = !std::isfinite(loss);
  if (bad_loss) c.losses.fetch_add(1, std::memory_order_relaxed);
  if (outcome == nn::StepOutcome::kNonFiniteGradient) {
    c.gradients.fetch_add(1, std::memory_order_relaxed);
  } else if (outcome == nn::StepOutcome::kNonFiniteWeights) {
    c.weights.fetch_add(1, std::memory_order_relaxed);
  }
  if ((bad_loss || outcome != nn::StepOutcome::kApplied) &&
      !c.logged.exchange(true, std::memory_order_relaxed)) {
    spdlog::warn(
        "learner: network {}: {}{}; {} (counted in the metric {}/nonfinite_steps and in "
        "nonfinite/*; further ones are counted, not logged)",
        names_[static_cast<size_t>(slot)], bad_loss ? "non-finite loss, " : "",
        nn::step_outcome_name(outcome),
        outcome == nn::StepOutcome::kApplied ? "step applied"
                                             : "step skipped, last good weights kept",
        names_[static_cast<size_t>(slot)]);
  }
}

uint64_t NonFiniteCounter::skipped(int slot) const {
  const Counts& c = *counts_[static_cast<size_t>(slot)];
  return c.gradients.load(std::memory_order_relaxed) + c.weights.load(std::memory_order_relaxed);
}

NonFiniteTotals NonFiniteCounter::totals() const {
  NonFiniteTotals t;
  for (const auto& c : counts_) {
    t.losses += c->losses.load(std::memory_order_relaxed);
    t.gradients += c->gradients.load(std::memory_order_relaxed);
    t.weights += c->weights.load(std::memory_order_relaxed);
  }
  return t;
}

void NonFiniteCounter::append_metrics(std::vector<Metric>& out, bool with_totals) const {
  for (int s = 0; s < size(); ++s) {
    out.push_back(
        {names_[static_cast<size_t>(s)] + "/nonfinite_steps", static_cast<double>(skipped(s))});
  }
  if (with_totals) append_totals(out, totals());
}

void NonFiniteCounter::append_totals(std::vector<Metric>& out, const NonFiniteTotals& totals) {
  out.push_back({"nonfinite/losses", static_cast<double>(totals.losses)});
  out.push_back({"nonfinite/gradients", static_cast<double>(totals.gradients)});
  out.push_back({"nonfinite/weights", static_cast<double>(totals.weights)});
}

}  // namespace cimarl
