// Episodes that end per agent (common/transition.h, done_i and frozen_i), for every algorithm:
// a done agent's target does not bootstrap, and rows where an agent was already frozen take
// no part in its losses (critics, actor, its own RND model).
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "learner/algorithm.h"
#include "tests/support/transition_rows.h"

namespace cimarl {
namespace {

const TransitionLayout kLayout{3, 6, 5};
constexpr int kBatch = 64;
const char* const kAlgorithms[] = {"ddpg", "maddpg", "cimaddpg", "maac", "cimaac"};

config::ExperimentConfig cfg_for(const std::string& algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.set_seed(3);
  cfg.mutable_train()->set_batch_size(kBatch);
  return cfg;
}

std::vector<float> rows(Rng& rng, float reward) {
  return test_support::noise_rows(kLayout, kBatch, rng, reward);
}

float& at(std::vector<float>& r, int b, int offset) {
  return r[static_cast<size_t>(b) * kLayout.row_width() + offset];
}

// The whole learner state after one round on `batch` (every batch of the round the same).
std::string state_after_round(const std::string& algorithm, const std::vector<float>& batch) {
  auto algo = make_algorithm(cfg_for(algorithm), kLayout);
  std::vector<const float*> ptrs(algo->batches_per_round(), batch.data());
  algo->update_round(ptrs.data());
  proto::LearnerState state;
  algo->save(&state);
  return state.SerializeAsString();
}

// Agent 0 frozen in the odd rows: what those rows say of agent 0's reward and end changes
// nothing, in any network; the same change in a row where agent 0 acted changes the state.
TEST(AgentDone, FrozenRowsTakeNoPartInTheAgentsLosses) {
  for (const char* algorithm : kAlgorithms) {
    SCOPED_TRACE(algorithm);
    Rng rng(11);
    std::vector<float> base = rows(rng, 0.5f);
    for (int b = 1; b < kBatch; b += 2) {
      at(base, b, kLayout.frozen_offset(0)) = 1.0f;
      at(base, b, kLayout.done_offset(0)) = 1.0f;
    }
    std::vector<float> frozen_changed = base;
    for (int b = 1; b < kBatch; b += 2) {
      at(frozen_changed, b, kLayout.reward_offset(0)) = 50.0f;
      at(frozen_changed, b, kLayout.done_offset(0)) = 0.0f;
    }
    std::vector<float> acting_changed = base;
    at(acting_changed, 0, kLayout.reward_offset(0)) = 50.0f;

    const std::string reference = state_after_round(algorithm, base);
    EXPECT_EQ(state_after_round(algorithm, frozen_changed), reference);
    EXPECT_NE(state_after_round(algorithm, acting_changed), reference);
  }
}

// Every agent done in every row: the target is the reward alone, so the critic's value of the
// actor's actions settles at the reward (1); without done it bootstraps well above it.
TEST(AgentDone, ADoneAgentsTargetDoesNotBootstrap) {
  for (const char* algorithm : kAlgorithms) {
    SCOPED_TRACE(algorithm);
    double q[2] = {0, 0};
    for (const int done : {0, 1}) {
      auto cfg = cfg_for(algorithm);
      cfg.mutable_train()->set_gamma(0.95f);
      cfg.mutable_train()->set_tau(0.05f);
      cfg.mutable_curiosity()->set_beta(0.0f);  // the actors follow Q_ex alone
      auto algo = make_algorithm(cfg, kLayout);
      Rng rng(5);
      std::vector<float> batch = rows(rng, 1.0f);
      for (int b = 0; b < kBatch; ++b) {
        for (int j = 0; j < kLayout.n_agents; ++j) {
          at(batch, b, kLayout.done_offset(j)) = static_cast<float>(done);
        }
      }
      std::vector<const float*> ptrs(algo->batches_per_round(), batch.data());
      for (int round = 0; round < 300; ++round) algo->update_round(ptrs.data());
      for (const Metric& m : algo->metrics()) {
        if (m.name == "agent0/q") q[done] = m.value;
      }
    }
    EXPECT_NEAR(q[1], 1.0, 0.25);
    EXPECT_GT(q[0], 2.0);
  }
}

}  // namespace
}  // namespace cimarl
