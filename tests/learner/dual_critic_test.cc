// CIMADDPG's dual critic against what the paper and docs/spec/algorithms.md say it is: the actor
// ascends Q_ex + beta * Q_in (eq. 7), Q_in regresses on the curiosity reward (eqs. 5, 6),
// Q_ex on the environment reward only (eqs. 3, 4), and the single-critic ablation puts
// r + r_cur into one critic. A fixed intrinsic reward stands in for RND where the test
// needs to know what the critics should converge to.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "learner/actor_critic.h"
#include "learner/intrinsic_reward.h"
#include "learner/maac.h"
#include "tests/support/transition_rows.h"

namespace cimarl {
namespace {

const TransitionLayout kLayout{3, 6, 5};
constexpr int kBatch = 64;

config::ExperimentConfig cfg_for(const std::string& algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.set_seed(7);
  cfg.mutable_train()->set_batch_size(kBatch);
  return cfg;
}

// Rows with uniform values, one-hot actions, env reward `reward` for every agent and terminal
// `terminal`.
std::vector<float> rows(Rng& rng, float reward, float terminal) {
  return test_support::noise_rows(kLayout, kBatch, rng, reward, terminal);
}

// The same curiosity reward for every sample and agent.
class ConstantReward final : public IntrinsicReward {
 public:
  explicit ConstantReward(float value) : values_(kBatch, value) {}
  void compute(const float* const* /*batches*/, ThreadPool& /*pool*/) override {}
  const float* reward(int /*agent*/) const override { return values_.data(); }
  void append_metrics(std::vector<Metric>& /*out*/) const override {}
  void save(proto::LearnerState* /*out*/) const override {}
  void load(const proto::LearnerState& /*in*/) override {}

 private:
  std::vector<float> values_;
};

double metric(const Algorithm& a, const std::string& name) {
  for (const Metric& m : a.metrics()) {
    if (m.name == name) return m.value;
  }
  ADD_FAILURE() << "no metric " << name;
  return 0;
}

// Runs `rounds` update rounds on fresh batches of the given reward and terminal flag.
void train(Algorithm& algo, int rounds, float reward, float terminal, uint64_t data_seed) {
  Rng rng(data_seed);
  for (int r = 0; r < rounds; ++r) {
    std::vector<std::vector<float>> b;
    std::vector<const float*> p;
    b.reserve(algo.batches_per_round());

    for (int i = 0; i < algo.batches_per_round(); ++i) b.push_back(rows(rng, reward, terminal));
    p.reserve(b.size());

    for (auto& x : b) p.push_back(x.data());
    algo.update_round(p.data());
  }
}

TEST(DualCritic, WithBetaZeroTheActorUpdateIsMaddpgs) {
  auto cim_cfg = cfg_for("cimaddpg");
  cim_cfg.mutable_curiosity()->set_beta(0.0f);
  ActorCritic maddpg(cfg_for("maddpg"), kLayout), cim(cim_cfg, kLayout);
  ASSERT_EQ(maddpg.policy().block(), cim.policy().block());  // same start
  train(maddpg, 3, 1.0f, 0.0f, 11);
  train(cim, 3, 1.0f, 0.0f, 11);
  EXPECT_EQ(maddpg.policy().block(), cim.policy().block());
  EXPECT_EQ(metric(maddpg, "agent1/critic_loss"), metric(cim, "agent1/critic_loss"));
}

TEST(DualCritic, WithBetaAboveZeroTheIntrinsicCriticReachesTheActor) {
  for (const float beta : {1.0f, 0.1f}) {
    auto with = cfg_for("cimaddpg"), without = cfg_for("cimaddpg");
    with.mutable_curiosity()->set_beta(beta);
    without.mutable_curiosity()->set_beta(0.0f);
    ActorCritic a(with, kLayout), b(without, kLayout);
    train(a, 1, 1.0f, 0.0f, 12);
    train(b, 1, 1.0f, 0.0f, 12);
    // Only the actor term differs between the two, so any difference came through Q_in.
    EXPECT_EQ(metric(a, "agent0/critic_loss"), metric(b, "agent0/critic_loss"));
    EXPECT_NE(a.policy().block(), b.policy().block()) << "beta " << beta;
  }
}

TEST(DualCritic, IntrinsicCriticLearnsAConstantCuriosityReward) {
  // Terminal transitions: each critic's fixed point is its own reward.
  auto cfg = cfg_for("cimaddpg");
  ActorCritic algo(cfg, kLayout);
  algo.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(algo, 300, 0.0f, 1.0f, 13);
  for (int i = 0; i < kLayout.n_agents; ++i) {
    const std::string p = "agent" + std::to_string(i) + "/";
    EXPECT_NEAR(metric(algo, p + "q_in"), 0.5, 0.05) << p;
    // q = Q_ex + beta Q_in with beta 1: the extrinsic critic stays at the env reward 0.
    EXPECT_NEAR(metric(algo, p + "q") - metric(algo, p + "q_in"), 0.0, 0.05) << p;
  }
}

TEST(DualCritic, IntrinsicCriticBootstrapsWithTheSharedDiscount) {
  auto cfg = cfg_for("cimaddpg");
  cfg.mutable_train()->set_gamma(0.5f);
  ActorCritic algo(cfg, kLayout);
  algo.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(algo, 600, 0.0f, 0.0f, 14);
  EXPECT_NEAR(metric(algo, "agent0/q_in"), 0.5 / (1 - 0.5), 0.1);  // r / (1 - gamma)
}

TEST(DualCritic, SingleCriticAblationTrainsOnRewardPlusCuriosity) {
  auto single_cfg = cfg_for("cimaddpg");
  single_cfg.mutable_curiosity()->set_dual_critic(false);
  ActorCritic single(single_cfg, kLayout);
  single.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(single, 300, 1.0f, 1.0f, 15);
  for (const Metric& m : single.metrics()) EXPECT_EQ(m.name.find("q_in"), std::string::npos);
  EXPECT_NEAR(metric(single, "agent0/q"), 1.5, 0.05);  // r + r_cur

  ActorCritic dual(cfg_for("cimaddpg"), kLayout);
  dual.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(dual, 300, 1.0f, 1.0f, 15);
  EXPECT_NEAR(metric(dual, "agent0/q") - metric(dual, "agent0/q_in"), 1.0, 0.05);  // r alone
}

// CI-MAAC: the same curiosity component and dual critic on MAAC's attention critic.
config::ExperimentConfig cimaac_cfg() {
  auto cfg = cfg_for("cimaac");
  cfg.mutable_maac()->set_heads(2);
  cfg.mutable_maac()->set_hidden(16);
  cfg.mutable_network()->set_hidden(16);
  return cfg;
}

TEST(DualCritic, CiMaacWithBetaZeroActsAsMaac) {
  auto maac_cfg = cimaac_cfg();
  maac_cfg.set_algorithm("maac");
  auto cfg = cimaac_cfg();
  cfg.mutable_curiosity()->set_beta(0.0f);
  Maac maac(maac_cfg, kLayout), cim(cfg, kLayout);
  ASSERT_TRUE(cim.curious());
  ASSERT_FALSE(maac.curious());
  train(maac, 3, 1.0f, 0.0f, 21);
  train(cim, 3, 1.0f, 0.0f, 21);
  EXPECT_EQ(maac.policy().block(), cim.policy().block());
  auto with = cimaac_cfg();
  Maac curious(with, kLayout);
  train(curious, 3, 1.0f, 0.0f, 21);
  EXPECT_NE(curious.policy().block(), maac.policy().block());
}

TEST(DualCritic, CiMaacIntrinsicCriticLearnsAConstantCuriosityReward) {
  Maac algo(cimaac_cfg(), kLayout);
  algo.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(algo, 300, 0.0f, 1.0f, 22);
  EXPECT_NEAR(metric(algo, "agent0/q_in"), 0.5, 0.05);
  // Its loss is reported, and small once it has learned the constant.
  EXPECT_GE(metric(algo, "agent0/critic_in_loss"), 0.0);
  EXPECT_LT(metric(algo, "agent0/critic_in_loss"), 0.01);
  auto single_cfg = cimaac_cfg();
  single_cfg.mutable_curiosity()->set_dual_critic(false);
  Maac single(single_cfg, kLayout);
  single.set_intrinsic_reward(std::make_unique<ConstantReward>(0.5f));
  train(single, 300, 1.0f, 1.0f, 22);
  // One critic on r + r_cur; Q_ex also carries MAAC's entropy bonus -alpha log pi' > 0.
  EXPECT_NEAR(metric(single, "agent0/q"), 1.5, 0.1);
}

TEST(DualCritic, CiMaacResumesWithItsIntrinsicCriticAndRnd) {
  Maac a(cimaac_cfg(), kLayout);
  train(a, 2, 1.0f, 0.0f, 23);
  proto::LearnerState state;
  a.save(&state);
  Maac b(cimaac_cfg(), kLayout);
  b.load(state);
  train(a, 2, 1.0f, 0.0f, 24);
  train(b, 2, 1.0f, 0.0f, 24);
  EXPECT_EQ(a.policy().block(), b.policy().block());
}

}  // namespace
}  // namespace cimarl
