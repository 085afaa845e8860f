// Google Benchmark programs for the learning core: one update round of all agents at
// batch 1024 (MADDPG, CIMADDPG) and actor inference for one environment step.
#include <benchmark/benchmark.h>

#include "learner/algorithm.h"
#include "nn/policy.h"

namespace cimarl {
namespace {

const TransitionLayout kSpread{3, 18, 5};

void BM_UpdateRound(benchmark::State& state, const char* algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.mutable_curiosity()->set_enabled(std::string(algorithm) == "cimaddpg");
  cfg.mutable_train()->set_threads(static_cast<int>(state.range(0)));
  auto algo = make_algorithm(cfg, kSpread);
  Rng rng(1);
  std::vector<nn::Params> batches(algo->batches_per_round());
  std::vector<const float*> ptrs;
  for (auto& b : batches) {
    b.resize(static_cast<size_t>(algo->batch_size()) * kSpread.row_width());
    for (auto& v : b) v = static_cast<float>(rng.uniform(-1, 1));
    for (int s = 0; s < algo->batch_size(); ++s) {  // flags 0: no per-agent ends
      std::fill_n(b.begin() + s * kSpread.row_width() + kSpread.done_offset(),
                  kSpread.row_width() - kSpread.done_offset(), 0.0f);
    }
    ptrs.push_back(b.data());
  }
  for (auto _ : state) algo->update_round(ptrs.data());
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("items = update rounds of 3 agents, batch 1024");
}
BENCHMARK_CAPTURE(BM_UpdateRound, maddpg, "maddpg")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_UpdateRound, cimaddpg, "cimaddpg")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);

// The rollout's per-step cost of acting: 3 actors, `range(0)` environments, Gumbel sampling.
void BM_ActorInference(benchmark::State& state) {
  const int envs = static_cast<int>(state.range(0));
  PolicySet policy(PolicyShape{3, 18, 5, 64, 2}, envs);
  Rng rng(2);
  policy.init(rng);
  std::vector<float> obs(3 * envs * 18), actions(3 * envs * 5);
  for (auto& v : obs) v = static_cast<float>(rng.uniform(-1, 1));
  for (auto _ : state) {
    policy.act(obs.data(), envs, true, 1.0f, rng, actions.data());
    benchmark::DoNotOptimize(actions.data());
  }
  state.SetItemsProcessed(state.iterations() * envs);
  state.SetLabel("items = env steps (3 agents acting)");
}
BENCHMARK(BM_ActorInference)->Arg(1)->Arg(64)->Arg(256);

// The forward passes alone (no sampling): what acting costs without the Gumbel draws.
void BM_ActorForward(benchmark::State& state) {
  const int envs = static_cast<int>(state.range(0));
  const PolicyShape shape{3, 18, 5, 64, 2};
  const nn::Mlp actor(shape.actor_shape());
  nn::MlpWorkspace ws(actor.shape(), envs);
  Rng rng(2);
  std::vector<float> params(actor.num_params());
  actor.init(params.data(), rng);
  std::vector<float> obs(3 * envs * 18);
  for (auto& v : obs) v = static_cast<float>(rng.uniform(-1, 1));
  for (auto _ : state) {
    for (int i = 0; i < 3; ++i) actor.forward(params.data(), obs.data() + i * envs * 18, envs, ws);
    benchmark::DoNotOptimize(ws.output().data());
  }
  state.SetItemsProcessed(state.iterations() * envs);
  state.SetLabel("items = env steps (3 actor forward passes)");
}
BENCHMARK(BM_ActorForward)->Arg(64)->Arg(256);

}  // namespace
}  // namespace cimarl

BENCHMARK_MAIN();
