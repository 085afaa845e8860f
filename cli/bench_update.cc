// `cimarl bench update` (one update round of all agents) and `cimarl bench train`
// (training episodes per second, updates included). They print the machine, the command
// line and the numbers; with --json the last line is one JSON object.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "common/config.h"
#include "common/machine.h"
#include "driver/trainer.h"
#include "learner/algorithm.h"
#include "sim/env.h"

namespace cimarl::cli {
namespace {

struct UpdateArgs {
  std::string algorithm = "maddpg";
  std::string scenario = "simple_spread";
  int batch = 1024;
  int rounds = 50;
  int threads = 1;
  bool json = false;
};

struct TrainArgs {
  std::string algorithm = "maddpg";
  std::string scenario = "simple_spread";
  int episodes = 1000;
  int threads = 1;
  bool json = false;
};

// Multiply-adds of one MLP forward pass over `batch` samples, counted as 2 FLOPs each.
double mlp_flops(int in, int hidden, int layers, int out, int batch) {
  double macs = static_cast<double>(in) * hidden + static_cast<double>(hidden) * out;
  macs += static_cast<double>(layers - 1) * hidden * hidden;
  return 2.0 * macs * batch;
}

// GEMM FLOPs of one round as ActorCritic::update_agent and Curiosity compute them: a backward
// pass costs one forward for the weight gradients plus one for the input gradients when those
// are needed. Elementwise work is not counted.
double round_flops(const config::ExperimentConfig& cfg, const sim::EnvSpec& spec) {
  const int n = spec.n_agents, o = spec.obs_dim, a = spec.act_dim, b = cfg.train().batch_size();
  const int h = cfg.network().hidden(), l = cfg.network().layers();
  if (cfg.algorithm() == "maac" || cfg.algorithm() == "cimaac") {
    // Maac::update_round: one attention-critic pass of all agents costs, per agent, the
    // state-action and state encoders, key/selector/value extractors (H x H each), the
    // head (2H -> H -> A) and the attention dot products and weighted sums over the N - 1
    // others. Round: target actors + target critic + critic fwd/bwd(weights and inputs)
    // + actors + critic fwd + actors bwd(weights).
    const int hc = cfg.maac().hidden();
    const double macs = static_cast<double>(o + a) * hc + static_cast<double>(o) * hc +
                        3.0 * hc * hc + 2.0 * hc * hc + static_cast<double>(hc) * a +
                        2.0 * (n - 1) * hc;
    const double fcrit = 2.0 * macs * b * n, fa = mlp_flops(o, h, l, a, b);
    return n * fa + fcrit + 3 * fcrit + n * fa + fcrit + n * fa;
  }
  const bool central = cfg.algorithm() != "ddpg";
  const bool curious = cfg.algorithm() == "cimaddpg" || cfg.curiosity().enabled();
  const bool dual = curious && cfg.curiosity().dual_critic();
  const int cin = central ? n * (o + a) : o + a;
  const double fa = mlp_flops(o, h, l, a, b), fc = mlp_flops(cin, h, l, 1, b);
  const int targets = central ? n : 1;
  // target actors + target critic + critic fwd/bwd(weights) + actor fwd + critic fwd/bwd(input)
  // + actor bwd(weights)
  double per_agent = targets * fa + fc + 2 * fc + fa + 2 * fc + fa;
  if (dual) per_agent += fc + 2 * fc + 2 * fc;
  double total = n * per_agent;
  if (curious) {
    const int rh = cfg.curiosity().rnd_hidden(), ro = cfg.curiosity().rnd_output();
    const double global = mlp_flops(n * o, rh, 2, ro, b), single = mlp_flops(o, rh, 2, ro, b);
    // per batch: target + predictor forward + predictor bwd(weights), global and N individual
    total += n * 3 * (global + n * single);
  }
  return total;
}

double cpu_mhz() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("cpu MHz", 0) == 0) return std::stod(line.substr(line.find(':') + 1));
  }
  return 0;
}

config::ExperimentConfig bench_config(const std::string& algorithm, const std::string& scenario,
                                      int threads) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario(scenario);
  cfg.mutable_curiosity()->set_enabled(algorithm == "cimaddpg");
  // MAAC's critic as wide as the actors, as in configs/maac_*.pbtxt (the paper's protocol).
  cfg.mutable_maac()->set_hidden(cfg.network().hidden());
  cfg.mutable_train()->set_threads(threads);
  validate(cfg, "bench");
  return cfg;
}

void print_machine(const std::string& command) {
  std::printf("machine: %s, %d cores (%s)\ncommand: %s\n", cpu_model().c_str(), cpu_count(),
              host_name().c_str(), command.c_str());
}

void run_update(const UpdateArgs& a, const std::string& command) {
  auto cfg = bench_config(a.algorithm, a.scenario, a.threads);
  cfg.mutable_train()->set_batch_size(a.batch);
  const sim::EnvSpec spec = sim::scenario_spec(cfg);
  const TransitionLayout layout{spec.n_agents, spec.obs_dim, spec.act_dim};
  auto algo = make_algorithm(cfg, layout);
  // Batches of plausible values: uniform in [-1, 1], actions as probability vectors.
  Rng rng(1);
  std::vector<nn::Params> batches(algo->batches_per_round());
  std::vector<const float*> ptrs;
  for (auto& batch : batches) {
    batch.resize(static_cast<size_t>(a.batch) * layout.row_width());
    for (auto& v : batch) v = static_cast<float>(rng.uniform(-1, 1));
    // Flags (done, frozen, terminal) 0: rows of a task without per-agent ends.
    for (int s = 0; s < a.batch; ++s) {
      std::fill_n(batch.begin() + s * layout.row_width() + layout.done_offset(),
                  layout.row_width() - layout.done_offset(), 0.0f);
    }
    ptrs.push_back(batch.data());
  }
  for (int i = 0; i < 3; ++i) algo->update_round(ptrs.data());  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < a.rounds; ++i) algo->update_round(ptrs.data());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double ms = 1e3 * s / a.rounds;
  const double gflops = round_flops(cfg, spec) / (ms * 1e-3) / 1e9;
  // Zen 4 and other AVX2/AVX-512 cores: two 256-bit FMA pipes = 32 FP32 FLOPs per cycle.
  const double peak = cpu_mhz() * 1e-3 * 32 * a.threads;
  print_machine(command);
  std::printf(
      "%s on %s, batch %d, %d threads: %.3f ms per update round (%d agents), "
      "%.1f GFLOP/s (%.0f%% of %.0f GFLOP/s = nominal clock x 32 FP32 FLOP/cycle x threads; cores "
      "boost above the nominal clock)\n",
      a.algorithm.c_str(), a.scenario.c_str(), a.batch, a.threads, ms, spec.n_agents, gflops,
      100 * gflops / std::max(peak, 1e-9), peak);
  if (a.json) {
    const nlohmann::json j = {{"benchmark", "update"},        {"algorithm", a.algorithm},
                              {"scenario", a.scenario},       {"batch", a.batch},
                              {"threads", a.threads},         {"rounds", a.rounds},
                              {"ms_per_round", ms},           {"gflops", gflops},
                              {"peak_gflops_estimate", peak}, {"cpu", cpu_model()}};
    std::printf("%s\n", j.dump().c_str());
  }
}

void run_train_bench(const TrainArgs& a, const std::string& command) {
  auto cfg = bench_config(a.algorithm, a.scenario, a.threads);
  TrainerOptions opt;
  opt.progress = false;
  opt.write_files = false;
  Trainer trainer(cfg, opt);
  // Untimed: fill the replay to the warm-up size, so the timed episodes all update.
  const int episode_length = sim::scenario_spec(cfg).episode_length;
  const int64_t warmup_episodes =
      (static_cast<int64_t>(cfg.train().batch_size()) * episode_length) / episode_length + 1;
  trainer.run(warmup_episodes);
  const int64_t updates0 = trainer.algorithm().updates();
  const int64_t steps0 = trainer.env_steps();
  const auto t0 = std::chrono::steady_clock::now();
  trainer.run(warmup_episodes + a.episodes);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int64_t updates = trainer.algorithm().updates() - updates0;
  // Counted, not episodes x length: episodes may end early in other simulators.
  const int64_t env_steps = trainer.env_steps() - steps0;
  print_machine(command);
  std::printf(
      "%s on %s: %d training episodes (%lld env steps, %lld update rounds) in %.3f s: "
      "%.0f episodes/s, %.2f s per 1000 episodes\n",
      a.algorithm.c_str(), a.scenario.c_str(), a.episodes, static_cast<long long>(env_steps),
      static_cast<long long>(updates), s, a.episodes / s, 1000 * s / a.episodes);
  if (a.json) {
    const nlohmann::json j = {{"benchmark", "train"},
                              {"algorithm", a.algorithm},
                              {"scenario", a.scenario},
                              {"episodes", a.episodes},
                              {"threads", a.threads},
                              {"updates", updates},
                              {"seconds", s},
                              {"episodes_per_s", a.episodes / s},
                              {"s_per_1000_episodes", 1000 * s / a.episodes},
                              {"cpu", cpu_model()}};
    std::printf("%s\n", j.dump().c_str());
  }
}

std::string command_line(const std::string& sub, const std::string& algorithm,
                         const std::string& scenario, const std::string& rest) {
  return "cimarl bench " + sub + " --algorithm " + algorithm + " --scenario " + scenario + rest;
}

}  // namespace

void register_bench_update_command(CLI::App& bench, CommandContext& ctx) {
  auto ua = std::make_shared<UpdateArgs>();
  CLI::App* update = bench.add_subcommand("update", "Time one update round of all agents");
  update->add_option("--algorithm", ua->algorithm, "ddpg, maddpg, cimaddpg or maac")
      ->capture_default_str();
  update->add_option("--scenario", ua->scenario, "Scenario (sets agents and shapes)")
      ->capture_default_str();
  update->add_option("--batch", ua->batch, "Batch size per agent")
      ->capture_default_str()
      ->check(at_least(1));
  update->add_option("--rounds", ua->rounds, "Timed rounds")
      ->capture_default_str()
      ->check(at_least(1));
  update->add_option("--threads", ua->threads, "Learner threads (agents in parallel)")
      ->capture_default_str()
      ->check(at_least(1));
  update->add_flag("--json", ua->json, "Last line: one JSON object with ms_per_round and gflops");
  update->callback([ua, &ctx] {
    run_update(*ua, command_line("update", ua->algorithm, ua->scenario,
                                 " --batch " + std::to_string(ua->batch) + " --rounds " +
                                     std::to_string(ua->rounds) + " --threads " +
                                     std::to_string(ua->threads) + (ua->json ? " --json" : "")));
    ctx.exit_code = 0;
  });

  auto ta = std::make_shared<TrainArgs>();
  CLI::App* train = bench.add_subcommand(
      "train", "Time training episodes after warm-up, updates included (shared defaults)");
  train->add_option("--algorithm", ta->algorithm, "ddpg, maddpg or cimaddpg")
      ->capture_default_str();
  train->add_option("--scenario", ta->scenario, "Scenario")->capture_default_str();
  train->add_option("--episodes", ta->episodes, "Timed episodes")
      ->capture_default_str()
      ->check(at_least(1));
  train->add_option("--threads", ta->threads, "Learner threads")
      ->capture_default_str()
      ->check(at_least(1));
  train->add_flag("--json", ta->json, "Last line: one JSON object with episodes_per_s");
  train->callback([ta, &ctx] {
    run_train_bench(*ta,
                    command_line("train", ta->algorithm, ta->scenario,
                                 " --episodes " + std::to_string(ta->episodes) + " --threads " +
                                     std::to_string(ta->threads) + (ta->json ? " --json" : "")));
    ctx.exit_code = 0;
  });
}

}  // namespace cimarl::cli
