#include "replay/rate_limiter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cimarl {

RateLimiter::RateLimiter(int64_t warmup, int64_t steps_per_update, float samples_per_insert,
                         int batch_size, int batches_per_round)
    : warmup_(warmup),
      steps_per_update_(steps_per_update),
      samples_per_insert_(samples_per_insert),
      batch_size_(batch_size),
      batches_per_round_(batches_per_round) {
  auto refuse = [](const std::string& field, const std::string& value, const char* range) {
    throw std::invalid_argument("rate limiter: " + field + " " + value + " (must be " + range +
                                ")");
  };
  if (warmup < 0) refuse("train.warmup_transitions (the warm-up)", std::to_string(warmup), ">= 0");
  if (steps_per_update < 1) {
    refuse("train.steps_per_update", std::to_string(steps_per_update), ">= 1");
  }
  if (!(samples_per_insert >= 0) || !std::isfinite(samples_per_insert)) {
    refuse("replay.samples_per_insert", std::to_string(samples_per_insert), "finite and >= 0");
  }
  if (batch_size < 1) refuse("train.batch_size", std::to_string(batch_size), ">= 1");
  if (batches_per_round < 1) refuse("batches per round", std::to_string(batches_per_round), ">= 1");
}

int64_t RateLimiter::warmup_of(const config::TrainConfig& train, int episode_length) {
  return train.warmup_transitions() >= 0
             ? train.warmup_transitions()
             : static_cast<int64_t>(train.batch_size()) * episode_length;
}

RateLimiter RateLimiter::from_config(const config::ExperimentConfig& cfg, int episode_length,
                                     int batches_per_round) {
  return RateLimiter(warmup_of(cfg.train(), episode_length), cfg.train().steps_per_update(),
                     cfg.replay().samples_per_insert(), cfg.train().batch_size(),
                     batches_per_round);
}

int64_t RateLimiter::rounds_due(int64_t* steps_since_update, int64_t stored) const {
  const int64_t rounds = *steps_since_update / steps_per_update_;
  *steps_since_update -= rounds * steps_per_update_;
  return stored >= warmup_ ? rounds : 0;
}

int64_t RateLimiter::first_round() const {
  return std::max<int64_t>(1, (warmup_ + steps_per_update_ - 1) / steps_per_update_);
}

uint64_t RateLimiter::batches_allowed(int64_t inserted) const {
  if (samples_per_insert_ > 0) {
    if (inserted < warmup_) return 0;
    return static_cast<uint64_t>(
        std::floor(static_cast<double>(samples_per_insert_) * (inserted - warmup_) / batch_size_));
  }
  // A round at every multiple k of steps_per_update at which replay already holds the warm-up.
  const int64_t k_max = inserted / steps_per_update_;
  if (k_max < first_round()) return 0;
  return static_cast<uint64_t>(k_max - first_round() + 1) * batches_per_round_;
}

uint64_t RateLimiter::insert_budget(int64_t inserted, uint64_t sampled,
                                    int max_unserved_rounds) const {
  if (max_unserved_rounds == 0) return std::numeric_limits<uint32_t>::max();
  const uint64_t limit_batches =
      sampled + static_cast<uint64_t>(max_unserved_rounds) * batches_per_round_;
  int64_t max_inserted;
  if (samples_per_insert_ > 0) {
    max_inserted = static_cast<int64_t>(std::floor(warmup_ + (limit_batches + 1.0) * batch_size_ /
                                                                 samples_per_insert_)) -
                   1;
  } else {
    const int64_t rounds = static_cast<int64_t>(limit_batches / batches_per_round_);
    max_inserted = (rounds + first_round()) * steps_per_update_ - 1;
  }
  return max_inserted > inserted ? static_cast<uint64_t>(max_inserted - inserted) : 0;
}

}  // namespace cimarl
