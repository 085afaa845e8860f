// The insert/sample rule of replay/rate_limiter.h on its own: the warm-up, the
// single-process schedule (samples_per_insert 0) in both of its forms, samples_per_insert
// > 0, and the insert budget that keeps what the rule allows within max_unserved_rounds.
#include "replay/rate_limiter.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace cimarl {
namespace {

TEST(RateLimiter, WarmupIsTheConfiguredOneOrBatchSizeTimesEpisodeLength) {
  config::TrainConfig train;
  train.set_batch_size(64);
  train.set_warmup_transitions(-1);
  EXPECT_EQ(RateLimiter::warmup_of(train, 25), 64 * 25);
  train.set_warmup_transitions(300);
  EXPECT_EQ(RateLimiter::warmup_of(train, 25), 300);
  train.set_warmup_transitions(0);
  EXPECT_EQ(RateLimiter::warmup_of(train, 25), 0);
}

TEST(RateLimiter, FromConfigTakesTheRunsFields) {
  config::ExperimentConfig cfg;
  cfg.mutable_train()->set_batch_size(32);
  cfg.mutable_train()->set_warmup_transitions(-1);
  cfg.mutable_train()->set_steps_per_update(50);
  cfg.mutable_replay()->set_samples_per_insert(0.25f);
  const RateLimiter r = RateLimiter::from_config(cfg, 10, 3);
  EXPECT_EQ(r.warmup(), 320);
  EXPECT_EQ(r.steps_per_update(), 50);
  EXPECT_FLOAT_EQ(r.samples_per_insert(), 0.25f);
  EXPECT_EQ(r.batches_per_round(), 3);
}

TEST(RateLimiter, RefusesFieldsOutOfRangeNamingThem) {
  auto message = [](auto make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] {
              RateLimiter(-1, 100, 0, 64, 3);
            }).find("train.warmup_transitions (the warm-up) -1"),
            std::string::npos);
  EXPECT_NE(message([] { RateLimiter(0, 0, 0, 64, 3); }).find("train.steps_per_update 0"),
            std::string::npos);
  EXPECT_NE(message([] { RateLimiter(0, 100, -0.5f, 64, 3); }).find("replay.samples_per_insert"),
            std::string::npos);
  EXPECT_NE(message([] {
              RateLimiter(0, 100, std::numeric_limits<float>::infinity(), 64, 3);
            }).find("replay.samples_per_insert"),
            std::string::npos);
  EXPECT_NE(message([] { RateLimiter(0, 100, 0, 0, 3); }).find("train.batch_size 0"),
            std::string::npos);
  EXPECT_NE(message([] { RateLimiter(0, 100, 0, 64, 0); }).find("batches per round 0"),
            std::string::npos);
}

// The single-process schedule: a round at every multiple of steps_per_update at which the
// warm-up is stored (warm-up 250, every 100: rounds at 300, 400, ...).
TEST(RateLimiter, SingleProcessScheduleCountsRoundsFromTheWarmup) {
  const RateLimiter r(250, 100, 0.0f, 64, 3);
  EXPECT_EQ(r.batches_allowed(0), 0u);
  EXPECT_EQ(r.batches_allowed(299), 0u);
  EXPECT_EQ(r.batches_allowed(300), 3u);
  EXPECT_EQ(r.batches_allowed(399), 3u);
  EXPECT_EQ(r.batches_allowed(400), 6u);
  EXPECT_EQ(r.batches_allowed(1000), 24u);
  // No warm-up: the first round at the first multiple, not at 0.
  const RateLimiter none(0, 100, 0.0f, 64, 1);
  EXPECT_EQ(none.batches_allowed(99), 0u);
  EXPECT_EQ(none.batches_allowed(100), 1u);
}

TEST(RateLimiter, RoundsDueKeepTheRemainderAndSkipRoundsBeforeTheWarmup) {
  const RateLimiter r(250, 100, 0.0f, 64, 3);
  int64_t steps = 250;
  EXPECT_EQ(r.rounds_due(&steps, 200), 0);  // two multiples passed, warm-up not stored
  EXPECT_EQ(steps, 50);
  steps += 60;
  EXPECT_EQ(r.rounds_due(&steps, 260), 1);
  EXPECT_EQ(steps, 10);
  steps += 350;  // one step of many envs can pass several multiples
  EXPECT_EQ(r.rounds_due(&steps, 610), 3);
  EXPECT_EQ(steps, 60);
  EXPECT_EQ(r.rounds_due(&steps, 610), 0);
  EXPECT_EQ(steps, 60);
}

// Transitions one at a time: the trainer's form (steps since the last round) and the
// replay's (total inserted) give the same rounds at the same transitions.
TEST(RateLimiter, BothFormsOfTheSingleProcessScheduleAgree) {
  for (const int64_t warmup : {0, 1, 99, 100, 101, 250, 1000}) {
    SCOPED_TRACE(warmup);
    const RateLimiter r(warmup, 100, 0.0f, 64, 2);
    int64_t steps = 0, rounds = 0;
    for (int64_t inserted = 1; inserted <= 2000; ++inserted) {
      ++steps;
      rounds += r.rounds_due(&steps, inserted);
      ASSERT_EQ(static_cast<uint64_t>(rounds) * 2, r.batches_allowed(inserted)) << inserted;
    }
  }
}

// samples_per_insert s > 0: floor(s x (inserted - warm-up) / batch_size) batches.
TEST(RateLimiter, SamplesPerInsertAllowsBatchesInProportionPastTheWarmup) {
  const RateLimiter r(1000, 100, 0.5f, 64, 3);
  EXPECT_EQ(r.batches_allowed(0), 0u);
  EXPECT_EQ(r.batches_allowed(999), 0u);
  EXPECT_EQ(r.batches_allowed(1000), 0u);
  EXPECT_EQ(r.batches_allowed(1127), 0u);  // 0.5 x 127 / 64 < 1
  EXPECT_EQ(r.batches_allowed(1128), 1u);  // 0.5 x 128 / 64 = 1
  EXPECT_EQ(r.batches_allowed(1000 + 128 * 10), 10u);
  // s = 2: two samples per insert, a batch every 32 transitions; steps_per_update unused.
  const RateLimiter fast(0, 100, 2.0f, 64, 3);
  EXPECT_EQ(fast.batches_allowed(31), 0u);
  EXPECT_EQ(fast.batches_allowed(32), 1u);
  EXPECT_EQ(fast.batches_allowed(3200), 100u);
}

TEST(RateLimiter, NoUnservedRoundLimitMeansNoInsertLimit) {
  const RateLimiter r(0, 100, 0.0f, 64, 3);
  EXPECT_EQ(r.insert_budget(5000, 0, 0), std::numeric_limits<uint32_t>::max());
  const RateLimiter s(0, 100, 1.0f, 64, 3);
  EXPECT_EQ(s.insert_budget(5000, 0, 0), std::numeric_limits<uint32_t>::max());
}

// What the budget promises: inserting it keeps batches_allowed within max_unserved_rounds
// rounds of what was sampled; inserting more than one round's transitions past it would not.
void expect_budget_bounds(const RateLimiter& r, int64_t round_transitions) {
  const int max_rounds = 2;
  for (int64_t inserted = 0; inserted <= 20000; inserted += 137) {
    for (uint64_t sampled = 0; sampled <= r.batches_allowed(inserted) + 12; sampled += 3) {
      const uint64_t limit = sampled + static_cast<uint64_t>(max_rounds) * r.batches_per_round();
      const uint64_t budget = r.insert_budget(inserted, sampled, max_rounds);
      if (r.batches_allowed(inserted) > limit) {
        EXPECT_EQ(budget, 0u) << inserted << " " << sampled;
        continue;
      }
      const int64_t to = inserted + static_cast<int64_t>(budget);
      ASSERT_LE(r.batches_allowed(to), limit) << inserted << " " << sampled;
      ASSERT_GT(r.batches_allowed(to + round_transitions), limit) << inserted << " " << sampled;
    }
  }
}

TEST(RateLimiter, InsertBudgetKeepsTheRuleWithinTheUnservedRoundsAtSamplesPerInsertZero) {
  const RateLimiter r(250, 100, 0.0f, 64, 3);
  expect_budget_bounds(r, 1);  // exact: one more transition reaches the next round
  // Budget from the start: rounds at 300 and 400 may go unserved, the one at 500 not.
  EXPECT_EQ(r.insert_budget(0, 0, 2), 499u);
  EXPECT_EQ(r.insert_budget(450, 6, 2), 249u);  // served to 400: rounds to 600 may wait
  EXPECT_EQ(r.insert_budget(600, 3, 2), 0u);    // 4 rounds allowed, 1 served: behind by 3
}

TEST(RateLimiter, InsertBudgetKeepsTheRuleWithinTheUnservedRoundsAtSamplesPerInsertAboveZero) {
  for (const float spi : {0.25f, 0.5f, 1.0f, 3.0f}) {
    SCOPED_TRACE(spi);
    const RateLimiter r(1000, 100, spi, 64, 3);
    // A batch is allowed every 64 / spi transitions: at most that many past the budget.
    expect_budget_bounds(r, static_cast<int64_t>(64 / spi) + 1);
  }
  // spi 1, batch 64, warm-up 1000, 3 batches a round, 2 rounds: 6 batches unserved at most;
  // the 7th is allowed at 1000 + 7 x 64 = 1448, so 1447 may be stored.
  const RateLimiter r(1000, 100, 1.0f, 64, 3);
  EXPECT_EQ(r.insert_budget(0, 0, 2), 1447u);
  EXPECT_EQ(r.insert_budget(1447, 0, 2), 0u);
  EXPECT_EQ(r.insert_budget(1447, 1, 2), 64u);
}

}  // namespace
}  // namespace cimarl
