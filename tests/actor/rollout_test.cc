// RolloutWorker: acting on several threads gives the same transitions as on one.
#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

#include "actor/rollout.h"
#include "sim/env.h"

namespace cimarl {
namespace {

// Rows of `steps` exploring steps of `envs` sparse_spread envs, actors acting on `threads`.
std::vector<float> rollout_rows(ActionMode mode, int envs, int threads, int steps) {
  sim::EnvOptions eo;
  eo.scenario = "sparse_spread";
  eo.num_envs = envs;
  eo.seed = 5;
  auto env = sim::make_env(eo);
  const sim::EnvSpec spec = env->spec();
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, 64, 2};
  ps.action_mode = mode;
  RolloutWorker worker(std::move(env), ps, 1.0f, Rng::derive(5, 7), threads);
  Rng init(11);
  worker.policy().init(init);
  const size_t width = worker.layout().row_width();
  std::vector<float> all, rows(envs * width);
  for (int s = 0; s < steps; ++s) {
    worker.step(rows.data());
    all.insert(all.end(), rows.begin(), rows.end());
  }
  return all;
}

TEST(RolloutWorkerThreads, ActingOnThreadsGivesTheSameTransitions) {
  for (const ActionMode mode : {ActionMode::kGumbelSoftmax, ActionMode::kCategorical}) {
    SCOPED_TRACE(mode == ActionMode::kCategorical ? "categorical" : "gumbel-softmax");
    const std::vector<float> one = rollout_rows(mode, 37, 1, 30);
    // 37 envs split unevenly: 19 + 18 and 13 + 13 + 11.
    EXPECT_EQ(one, rollout_rows(mode, 37, 2, 30));
    EXPECT_EQ(one, rollout_rows(mode, 37, 3, 30));
    // The rows are not all alike (the check above would pass on constant output).
    EXPECT_NE(std::vector<float>(one.begin(), one.begin() + 40),
              std::vector<float>(one.begin() + 40, one.begin() + 80));
  }
}

TEST(RolloutWorkerThreads, MoreThreadsThanEnvsAndBadCounts) {
  EXPECT_EQ(rollout_rows(ActionMode::kGumbelSoftmax, 2, 1, 5),
            rollout_rows(ActionMode::kGumbelSoftmax, 2, 4, 5));
  EXPECT_THROW(rollout_rows(ActionMode::kGumbelSoftmax, 2, 0, 1), std::invalid_argument);
}

TEST(PolicySetAct, RefusesBatchesOutsideItsWorkspace) {
  PolicySet policy(PolicyShape{3, 18, 5, 64, 2}, 8);
  Rng rng(1);
  policy.init(rng);
  std::vector<float> obs(3 * 9 * 18, 0.1f), actions(3 * 9 * 5);
  EXPECT_NO_THROW(policy.act(obs.data(), 8, true, 1.0f, rng, actions.data()));
  EXPECT_THROW(policy.act(obs.data(), 9, true, 1.0f, rng, actions.data()), std::invalid_argument);
  EXPECT_THROW(policy.act(obs.data(), 0, true, 1.0f, rng, actions.data()), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl
