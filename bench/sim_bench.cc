// Particle-world step throughput: env steps per second (one step = every agent of one env
// acting once), resets included, with a fixed cycled set of random one-hot actions.
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "common/random.h"
#include "sim/env.h"

namespace {

void step_scenario(benchmark::State& state, const std::string& scenario) {
  cimarl::sim::EnvOptions options;
  options.scenario = scenario;
  options.num_envs = static_cast<int>(state.range(0));
  options.threads = static_cast<int>(state.range(1));
  auto env = cimarl::sim::make_env(options);
  const cimarl::sim::EnvSpec& spec = env->spec();
  const size_t batch = static_cast<size_t>(spec.n_agents) * env->num_envs() * spec.act_dim;
  constexpr size_t kActionSets = 16;
  std::vector<float> actions(batch * kActionSets, 0.0f);
  cimarl::Rng rng(12345);
  for (size_t i = 0; i < actions.size(); i += static_cast<size_t>(spec.act_dim)) {
    actions[i + rng.below(static_cast<uint64_t>(spec.act_dim))] = 1.0f;
  }
  size_t set = 0;
  for (auto _ : state) {
    env->step(&actions[batch * set]);
    env->reset_done();
    set = (set + 1) % kActionSets;
    benchmark::DoNotOptimize(env->observations());
  }
  state.SetItemsProcessed(state.iterations() * env->num_envs());
}

void BM_SimpleSpreadStep(benchmark::State& state) { step_scenario(state, "simple_spread"); }
void BM_SparseSpreadStep(benchmark::State& state) { step_scenario(state, "sparse_spread"); }
void BM_SparseDomainStep(benchmark::State& state) { step_scenario(state, "sparse_domain"); }

// Args: {envs, threads}.
BENCHMARK(BM_SimpleSpreadStep)
    ->Args({64, 1})
    ->Args({256, 1})
    ->Args({1024, 1})
    ->Args({4096, 1})
    ->Args({4096, 2});
BENCHMARK(BM_SparseSpreadStep)->Args({256, 1});
BENCHMARK(BM_SparseDomainStep)->Args({256, 1});

}  // namespace

BENCHMARK_MAIN();
