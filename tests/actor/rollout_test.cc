// RolloutWorker: acting on several threads gives the same transitions as on one.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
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

// Actors whose weights are finite but so large that their forward pass overflows give NaN
// actions: step() refuses them, naming the agent, the env and the version, before any env is
// stepped; the same worker with sane weights acts on.
TEST(RolloutWorkerNonFinite, AnOverflowingActorIsRefusedBeforeTheEnvsStep) {
  sim::EnvOptions eo;
  eo.scenario = "sparse_spread";
  eo.num_envs = 4;
  eo.seed = 5;
  auto env = sim::make_env(eo);
  const sim::EnvSpec spec = env->spec();
  const PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, 64, 2};
  RolloutWorker worker(std::move(env), ps, 1.0f, Rng::derive(5, 7), 1);
  Rng init(11);
  worker.policy().init(init);
  const nn::Params sane = worker.policy().block();
  nn::Params blown = sane;
  for (float& w : blown) w *= 1e30f;  // finite, as a learner's blown-up step leaves them
  worker.set_policy(blown, 7);
  std::vector<float> rows(4 * worker.layout().row_width());
  const std::vector<float> obs_before(worker.env().observations(),
                                      worker.env().observations() + 3 * 4 * spec.obs_dim);
  try {
    worker.step(rows.data());
    FAIL() << "no NonFiniteActions";
  } catch (const NonFiniteActions& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("the actor of agent 0 gave a non-finite action"), std::string::npos)
        << what;
    EXPECT_NE(what.find("in env 0 with policy version 7"), std::string::npos) << what;
  }
  EXPECT_EQ(obs_before, std::vector<float>(worker.env().observations(),
                                           worker.env().observations() + 3 * 4 * spec.obs_dim));
  worker.set_policy(sane, 8);
  worker.step(rows.data());
  for (const float x : rows) ASSERT_TRUE(std::isfinite(x));
}

// The per-agent flags of TurtleBot3 rows (common/transition.h): done_i from the event's row
// on, frozen_i from the row after it, a frozen robot's next observation shows no command, and
// a new episode starts with every flag 0. Particle rows carry none.
TEST(RolloutWorkerFlags, RowsCarryEachRobotsOwnEpisodeEnd) {
  sim::EnvOptions eo;
  eo.scenario = "turtlebot3_nav";
  eo.num_envs = 4;
  eo.seed = 3;
  auto env = sim::make_env(eo);
  const sim::EnvSpec spec = env->spec();
  RolloutWorker worker(std::move(env),
                       PolicyShape{spec.n_agents, spec.obs_dim, spec.act_dim, 16, 1}, 1.0f,
                       Rng::derive(3, 7), 1);
  Rng init(4);
  worker.policy().init(init);
  const TransitionLayout& l = worker.layout();
  const size_t width = l.row_width();
  std::vector<float> rows(4 * width), previous(4 * width, 0.0f);
  std::vector<bool> starts(4, true);
  int events = 0, frozen_rows = 0;
  for (int s = 0; s < 600; ++s) {
    worker.step(rows.data());
    for (int e = 0; e < 4; ++e) {
      const float* row = rows.data() + e * width;
      const float* before = previous.data() + e * width;
      for (int j = 0; j < l.n_agents; ++j) {
        const float done = row[l.done_offset(j)], frozen = row[l.frozen_offset(j)];
        const float last_done = starts[e] ? 0.0f : before[l.done_offset(j)];
        ASSERT_EQ(frozen, last_done) << "step " << s << " env " << e << " robot " << j;
        if (frozen == 1.0f) {
          ASSERT_EQ(done, 1.0f);
          ASSERT_EQ(row[l.reward_offset(j)], 0.0f);
          ++frozen_rows;
        }
        if (done == 1.0f && frozen == 0.0f) {  // the event's row
          ASSERT_EQ(std::abs(row[l.reward_offset(j)]), 10.0f);
          ++events;
        }
        if (done == 1.0f) {  // stopped: the next observation shows no command
          ASSERT_EQ(row[l.next_obs_offset(j) + spec.obs_dim - 2], 0.0f);
          ASSERT_EQ(row[l.next_obs_offset(j) + spec.obs_dim - 1], 0.0f);
        }
      }
      starts[e] = false;
    }
    for (const EpisodeResult& r : worker.finished()) starts[r.env] = true;
    previous = rows;
  }
  EXPECT_GT(events, 5);
  EXPECT_GT(frozen_rows, 5);
}

TEST(RolloutWorkerFlags, ParticleRowsCarryNoAgentEnds) {
  const std::vector<float> rows = rollout_rows(ActionMode::kGumbelSoftmax, 3, 1, 30);
  sim::EnvOptions eo;
  eo.scenario = "sparse_spread";
  const sim::EnvSpec spec = sim::scenario_spec(eo);
  const TransitionLayout l{spec.n_agents, spec.obs_dim, spec.act_dim};
  for (size_t t = 0; t < rows.size() / l.row_width(); ++t) {
    for (int k = l.done_offset(); k < l.terminal_offset(); ++k) {
      ASSERT_EQ(rows[t * l.row_width() + k], 0.0f);
    }
  }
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
