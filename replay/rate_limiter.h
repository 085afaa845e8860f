// The rule between inserting transitions into replay and sampling batches from it, one for
// the single-process trainer (driver/trainer.h) and the replay service
// (distributed/replay_service.h), as Reverb's rate limiter sits on its table:
//  - nothing is sampled before the warm-up is stored (train.warmup_transitions; -1 means
//    train.batch_size x the episode length);
//  - replay.samples_per_insert 0, the single-process schedule: one update round (the
//    algorithm's batches, times train.updates_per_round) at every multiple of
//    train.steps_per_update inserted transitions at which the warm-up is stored;
//  - samples_per_insert s > 0: floor(s x (inserted - warm-up) / batch_size) batches in all.
// Its other side is the insert budget: how many more transitions may be inserted before the
// sampler falls more than replay.max_unserved_rounds rounds behind what the rule allows.
#pragma once

#include <cstdint>

#include "common/proto/config.pb.h"

namespace cimarl {

class RateLimiter {
 public:
  // Throws std::invalid_argument naming the field when one is out of range.
  RateLimiter(int64_t warmup, int64_t steps_per_update, float samples_per_insert, int batch_size,
              int batches_per_round);
  // The run's rule: warm-up of `train`, steps_per_update, replay.samples_per_insert,
  // batch_size; `batches_per_round` is the algorithm's times train.updates_per_round.
  static RateLimiter from_config(const config::ExperimentConfig& cfg, int episode_length,
                                 int batches_per_round);
  // The warm-up in transitions: train.warmup_transitions, or batch_size x episode_length
  // when that is -1.
  static int64_t warmup_of(const config::TrainConfig& train, int episode_length);

  int64_t warmup() const { return warmup_; }
  int64_t steps_per_update() const { return steps_per_update_; }
  float samples_per_insert() const { return samples_per_insert_; }
  int batches_per_round() const { return batches_per_round_; }

  // The single-process schedule counted from the steps since the last round (which a
  // checkpoint keeps, so that a resumed run goes on where it was): the rounds due for the
  // multiples of steps_per_update in *steps_since_update, which keeps the remainder; none of
  // them is done (they are skipped, not postponed) while `stored` is below the warm-up.
  int64_t rounds_due(int64_t* steps_since_update, int64_t stored) const;

  // Batches that may have been sampled in all once `inserted` transitions were inserted.
  uint64_t batches_allowed(int64_t inserted) const;

  // Transitions that may still be inserted after `inserted`, with `sampled` batches sampled,
  // so that what the rule allows stays within max_unserved_rounds rounds of `sampled`
  // (0 when it is already there); max_unserved_rounds 0: no limit (UINT32_MAX).
  uint64_t insert_budget(int64_t inserted, uint64_t sampled, int max_unserved_rounds) const;

 private:
  // The first multiple of steps_per_update at which the warm-up is stored (>= 1).
  int64_t first_round() const;

  int64_t warmup_;
  int64_t steps_per_update_;
  float samples_per_insert_;
  int batch_size_;
  int batches_per_round_;
};

}  // namespace cimarl
