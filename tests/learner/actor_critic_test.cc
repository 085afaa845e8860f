#include "learner/actor_critic.h"
#include "tests/support/transition_rows.h"

#include <gtest/gtest.h>

namespace cimarl {
namespace {

const TransitionLayout kLayout{3, 18, 5};

config::ExperimentConfig cfg_for(const std::string& algorithm, int threads = 1) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_threads(threads);
  return cfg;
}

std::vector<float> batch(int size, Rng& rng) {
  std::vector<float> rows(static_cast<size_t>(size) * kLayout.row_width());
  for (int b = 0; b < size; ++b) {
    float* r = rows.data() + b * kLayout.row_width();
    for (int k = 0; k < kLayout.row_width(); ++k) r[k] = static_cast<float>(rng.uniform(-1, 1));
    r[kLayout.terminal_offset()] = 0.0f;
  }
  test_support::clear_agent_flags(kLayout, rows.data(), static_cast<size_t>(size));
  return rows;
}

TEST(ActorCritic, CriticInputsFollowTheAlgorithm) {
  ActorCritic ddpg(cfg_for("ddpg"), kLayout);
  EXPECT_EQ(ddpg.critic_input_dim(), 18 + 5);
  ActorCritic maddpg(cfg_for("maddpg"), kLayout);
  EXPECT_EQ(maddpg.critic_input_dim(), 3 * (18 + 5));
  EXPECT_EQ(maddpg.curiosity(), nullptr);
  ActorCritic cim(cfg_for("cimaddpg"), kLayout);
  ASSERT_NE(cim.curiosity(), nullptr);
  EXPECT_EQ(cim.curiosity()->num_models(), 4);  // N + 1 RND models
  auto bad = cfg_for("ddpg");
  bad.mutable_curiosity()->set_enabled(true);
  EXPECT_THROW(ActorCritic(bad, kLayout), std::invalid_argument);
}

// The critic regresses onto a constant reward: with gamma 0 its loss must fall.
TEST(ActorCritic, CriticLearnsAConstantReward) {
  for (const std::string algorithm : {"ddpg", "maddpg", "cimaddpg"}) {
    SCOPED_TRACE(algorithm);
    auto cfg = cfg_for(algorithm);
    cfg.mutable_train()->set_gamma(0.0f);
    ActorCritic algo(cfg, kLayout);
    Rng rng(1);
    double first = -1, last = 0;
    for (int round = 0; round < 150; ++round) {
      std::vector<std::vector<float>> b;
      std::vector<const float*> p;
      for (int i = 0; i < 3; ++i) {
        b.push_back(batch(64, rng));
        for (int s = 0; s < 64; ++s) {
          for (int j = 0; j < 3; ++j) {
            b.back()[s * kLayout.row_width() + kLayout.reward_offset(j)] = 2.0f;
          }
        }
      }
      p.reserve(b.size());

      for (auto& x : b) p.push_back(x.data());
      algo.update_round(p.data());
      const double loss = algo.metrics()[0].value;
      ASSERT_EQ(algo.metrics()[0].name, "agent0/critic_loss");
      if (first < 0) first = loss;
      last = loss;
    }
    EXPECT_LT(last, 0.05 * first);
  }
}

// The actor moves towards the action the critic rewards: reward = a_i[1] of the batch.
TEST(ActorCritic, ActorLearnsTheRewardedAction) {
  auto cfg = cfg_for("maddpg");
  cfg.mutable_train()->set_gamma(0.0f);
  ActorCritic algo(cfg, kLayout);
  Rng rng(2);
  for (int round = 0; round < 300; ++round) {
    std::vector<std::vector<float>> b;
    std::vector<const float*> p;
    for (int i = 0; i < 3; ++i) {
      b.push_back(batch(64, rng));
      for (int s = 0; s < 64; ++s) {
        float* row = b.back().data() + s * kLayout.row_width();
        // Actions as random probability vectors; the reward of agent j is its action[1].
        for (int j = 0; j < 3; ++j) {
          float sum = 0;
          for (int k = 0; k < 5; ++k) {
            sum += (row[kLayout.act_offset(j) + k] = static_cast<float>(rng.uniform()));
          }
          for (int k = 0; k < 5; ++k) row[kLayout.act_offset(j) + k] /= sum;
          row[kLayout.reward_offset(j)] = row[kLayout.act_offset(j) + 1];
        }
      }
    }
    p.reserve(b.size());

    for (auto& x : b) p.push_back(x.data());
    algo.update_round(p.data());
  }
  // Greedy action of every agent on fresh observations is action 1.
  PolicySet policy = algo.policy();
  PolicySet eval(policy.shape(), 16);
  eval.block() = policy.block();
  std::vector<float> obs(3 * 16 * 18), act(3 * 16 * 5);
  for (auto& v : obs) v = static_cast<float>(rng.uniform(-1, 1));
  eval.act(obs.data(), 16, false, 1.0f, rng, act.data());
  int best = 0;
  for (int s = 0; s < 3 * 16; ++s) {
    const float* a = act.data() + s * 5;
    best += (std::max_element(a, a + 5) - a) == 1;
  }
  EXPECT_GE(best, 44) << "of 48 agent-observations";
}

TEST(ActorCritic, UpdatesAreDeterministicAndThreadCountDoesNotMatter) {
  for (const std::string algorithm : {"maddpg", "cimaddpg"}) {
    SCOPED_TRACE(algorithm);
    ActorCritic one(cfg_for(algorithm, 1), kLayout), two(cfg_for(algorithm, 2), kLayout);
    auto other_seed = cfg_for(algorithm, 1);
    other_seed.set_seed(2);
    ActorCritic other(other_seed, kLayout);
    EXPECT_NE(one.policy().block(), other.policy().block());
    Rng rng(3);
    for (int round = 0; round < 5; ++round) {
      std::vector<std::vector<float>> b = {batch(64, rng), batch(64, rng), batch(64, rng)};
      const float* p[3] = {b[0].data(), b[1].data(), b[2].data()};
      one.update_round(p);
      two.update_round(p);
    }
    EXPECT_EQ(one.policy().block(), two.policy().block());
    EXPECT_EQ(one.updates(), 5);
    EXPECT_EQ(one.policy().version(), 5u);
  }
}

TEST(ActorCritic, BetaDecaysLinearlyToZeroOverTheConfiguredRounds) {
  auto cfg = cfg_for("cimaddpg");
  cfg.mutable_curiosity()->set_beta(0.8f);
  ActorCritic constant(cfg, kLayout);
  cfg.mutable_curiosity()->set_beta_decay_rounds(4);
  ActorCritic decaying(cfg, kLayout);
  Rng rng(3);
  const float expected[] = {0.8f, 0.6f, 0.4f, 0.2f, 0.0f, 0.0f};
  for (int round = 0; round < 6; ++round) {
    EXPECT_FLOAT_EQ(decaying.current_beta(), expected[round]) << round;
    EXPECT_FLOAT_EQ(constant.current_beta(), 0.8f);
    std::vector<std::vector<float>> b = {batch(64, rng), batch(64, rng), batch(64, rng)};
    const float* p[3] = {b[0].data(), b[1].data(), b[2].data()};
    decaying.update_round(p);
    constant.update_round(p);
  }
  // Once beta is 0 the actors follow Q_ex only: they differ from the constant-beta ones.
  EXPECT_NE(decaying.policy().block(), constant.policy().block());
}

}  // namespace
}  // namespace cimarl
