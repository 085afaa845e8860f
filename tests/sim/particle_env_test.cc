#include "sim/particle/particle_env.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/env.h"
#include "sim/particle/scenario_registry.h"

namespace cimarl::sim {
namespace {

std::unique_ptr<VectorEnv> make(const std::string& scenario, int envs, uint64_t seed,
                                int threads = 1) {
  EnvOptions options;
  options.scenario = scenario;
  options.num_envs = envs;
  options.seed = seed;
  options.threads = threads;
  return make_env(options);
}

// Observations and rewards of `steps` steps under fixed random one-hot actions.
std::vector<float> rollout(VectorEnv& env, int steps) {
  const EnvSpec& spec = env.spec();
  const size_t batch = static_cast<size_t>(spec.n_agents) * env.num_envs() * spec.act_dim;
  std::vector<float> actions(batch);
  Rng policy(4242);
  std::vector<float> trace(env.observations(),
                           env.observations() + spec.n_agents * env.num_envs() * spec.obs_dim);
  for (int s = 0; s < steps; ++s) {
    std::fill(actions.begin(), actions.end(), 0.0f);
    for (size_t i = 0; i < batch; i += spec.act_dim) actions[i + policy.below(spec.act_dim)] = 1.0f;
    env.step(actions.data());
    trace.insert(trace.end(), env.observations(),
                 env.observations() + spec.n_agents * env.num_envs() * spec.obs_dim);
    trace.insert(trace.end(), env.rewards(), env.rewards() + spec.n_agents * env.num_envs());
    env.reset_done();
  }
  return trace;
}

TEST(MakeEnv, KnowsTheFourScenarios) {
  EXPECT_EQ(scenario_names(), (std::vector<std::string>{"simple_spread", "sparse_spread",
                                                        "sparse_domain", "turtlebot3_nav"}));
  for (const std::string& name : scenario_names()) {
    EXPECT_EQ(make(name, 2, 1)->spec().scenario, name);
  }
}

TEST(MakeEnv, UnknownScenarioNamesItAndTheKnownOnes) {
  try {
    make("simple_spred", 1, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'simple_spred'"), std::string::npos) << what;
    EXPECT_NE(what.find("simple_spread, sparse_spread, sparse_domain"), std::string::npos) << what;
  }
}

TEST(MakeEnv, BadOptionsNameTheField) {
  EXPECT_THROW(make("simple_spread", 0, 1), std::invalid_argument);
  EXPECT_THROW(make("simple_spread", 4, 1, 0), std::invalid_argument);
}

TEST(Determinism, SameSeedBitIdenticalDifferentSeedDifferent) {
  for (const std::string& name : scenario_names()) {
    const auto a = rollout(*make(name, 5, 7), 100);
    const auto b = rollout(*make(name, 5, 7), 100);
    const auto c = rollout(*make(name, 5, 8), 100);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float))) << name;
    EXPECT_NE(a, c) << name;
  }
}

TEST(Determinism, ThreadCountDoesNotChangeResults) {
  for (const std::string& name : scenario_names()) {
    const auto one = rollout(*make(name, 13, 3, 1), 60);
    const auto three = rollout(*make(name, 13, 3, 3), 60);
    EXPECT_EQ(0, std::memcmp(one.data(), three.data(), one.size() * sizeof(float))) << name;
    // More threads than envs: empty slices are fine.
    const auto many = rollout(*make(name, 2, 3, 4), 10);
    const auto single = rollout(*make(name, 2, 3, 1), 10);
    EXPECT_EQ(many, single) << name;
  }
}

TEST(Determinism, EnvKUsesStreamBasePlusK) {
  // Env 1 of a batch starting at stream 0 draws the episode of env 0 of a batch at stream 1.
  EnvOptions options;
  options.scenario = "sparse_domain";
  options.num_envs = 2;
  particle::ParticleEnv wide(particle::make_scenario("sparse_domain"), options);
  options.num_envs = 1;
  options.stream_base = 1;
  particle::ParticleEnv shifted(particle::make_scenario("sparse_domain"), options);
  double pos_a[8], vel_a[8], areas_a[4], pos_b[8], vel_b[8], areas_b[4];
  wide.get_state(1, pos_a, vel_a, areas_a);
  shifted.get_state(0, pos_b, vel_b, areas_b);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(pos_a[i], pos_b[i]);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(areas_a[i], areas_b[i]);
}

TEST(Episodes, FixedLengthMetricsAndReset) {
  for (const std::string& name : particle::particle_scenario_names()) {
    auto env = make(name, 3, 1);
    const EnvSpec& spec = env->spec();
    std::vector<float> actions(static_cast<size_t>(spec.n_agents) * 3 * spec.act_dim, 0.0f);
    for (int s = 1; s <= spec.episode_length; ++s) {
      env->step(actions.data());
      for (int e = 0; e < 3; ++e) {
        EXPECT_EQ(env->episode_step()[e], s);
        EXPECT_EQ(env->episode_done()[e], s == spec.episode_length ? 1 : 0);
        EXPECT_EQ(env->terminal()[e], 0);
        for (int a = 1; a < spec.n_agents; ++a) {
          EXPECT_EQ(env->rewards()[a * 3 + e], env->rewards()[e]);
        }
      }
    }
    for (int e = 0; e < 3; ++e) {
      const double coverage = env->metrics()[2 * e];
      EXPECT_GE(coverage, 0.0);
      EXPECT_LE(coverage, name == "sparse_domain" ? 2.0 : 3.0);
      EXPECT_GT(env->metrics()[2 * e + 1], 0.0);
    }
    env->reset_done();
    for (int e = 0; e < 3; ++e) {
      EXPECT_EQ(env->episode_step()[e], 0);
      EXPECT_EQ(env->episode_done()[e], 0);
    }
  }
}

TEST(ParticleEnv, SetStateWritesObservationsAndRngStateRoundTrips) {
  EnvOptions options;
  options.num_envs = 2;
  particle::ParticleEnv env(particle::make_scenario("simple_spread"), options);
  const double pos[6] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, vel[6] = {1, 2, 3, 4, 5, 6};
  const double landmarks[6] = {-0.1, -0.2, -0.3, -0.4, -0.5, -0.6};
  env.set_state(1, pos, vel, landmarks);
  const float* obs_agent2_env1 = env.observations() + (2 * 2 + 1) * 18;
  EXPECT_FLOAT_EQ(obs_agent2_env1[0], 5.0f);
  EXPECT_FLOAT_EQ(obs_agent2_env1[3], 0.6f);
  EXPECT_FLOAT_EQ(obs_agent2_env1[4], -0.6f);
  EXPECT_THROW(env.set_state(2, pos, vel, landmarks), std::out_of_range);

  const std::vector<uint64_t> saved = env.rng_state();
  ASSERT_EQ(saved.size(), 8u);
  env.reset_all();
  double first[6], v[6], l[6], second[6];
  env.get_state(0, first, v, l);
  env.set_rng_state(saved);
  env.reset_all();
  env.get_state(0, second, v, l);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(first[i], second[i]);
  EXPECT_THROW(env.set_rng_state({1, 2, 3}), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl::sim
