// `cimarl bench ...`: end-to-end throughput figures printed with the machine and the
// command line. `bench env` is here; `bench update` lives in bench_update.cc.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "common/config.h"
#include "common/machine.h"
#include "common/random.h"
#include "sim/env.h"

namespace cimarl::cli {

namespace {

struct BenchEnvArgs {
  std::string scenario = "simple_spread";
  int envs = 256;
  int threads = 1;
  double seconds = 3.0;
  bool json = false;
  std::vector<std::string> sets;  // config overrides feeding env_options (e.g. env.fidelity)
  std::string command_line;
};

void run_bench_env(const BenchEnvArgs& args) {
  if (!(args.seconds > 0.0)) throw std::invalid_argument("--seconds must be > 0");
  config::ExperimentConfig cfg;
  apply_overrides(cfg, args.sets);
  sim::EnvOptions options = sim::env_options(cfg);
  options.scenario = args.scenario;
  options.num_envs = args.envs;
  options.threads = args.threads;
  options.seed = 1;
  auto env = sim::make_env(options);
  const sim::EnvSpec& spec = env->spec();
  const size_t batch =
      static_cast<size_t>(spec.n_agents) * env->num_envs() * static_cast<size_t>(spec.act_dim);
  // A fixed set of random one-hot action batches, cycled, so the policy costs nothing.
  constexpr int kActionSets = 16;
  std::vector<float> actions(batch * kActionSets, 0.0f);
  Rng rng(12345);
  for (size_t i = 0; i < actions.size(); i += static_cast<size_t>(spec.act_dim)) {
    actions[i + rng.below(static_cast<uint64_t>(spec.act_dim))] = 1.0f;
  }
  auto step_block = [&](int steps, int64_t& counter) {
    for (int s = 0; s < steps; ++s) {
      env->step(&actions[batch * static_cast<size_t>(counter % kActionSets)]);
      env->reset_done();
      ++counter;
    }
  };
  using Clock = std::chrono::steady_clock;
  // Steps for `seconds` in blocks of up to ~50k env steps between clock reads; a block
  // doubles only while it takes under 50 ms, so slow worlds (a DART step costs ~10^4
  // particle steps) overrun the duration by little.
  const int max_block = std::max(1, 50000 / env->num_envs());
  auto run_for = [&](double seconds, int64_t& batches) {
    const auto start = Clock::now();
    double elapsed = 0.0;
    for (int block = 1; elapsed < seconds;) {
      const double before = elapsed;
      step_block(block, batches);
      elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      if (elapsed - before < 0.05) block = std::min(2 * block, max_block);
    }
    return elapsed;
  };
  int64_t batches = 0;
  run_for(std::min(0.2, args.seconds), batches);  // warm-up: caches, page faults, threads
  batches = 0;
  const double elapsed = run_for(args.seconds, batches);
  const double env_steps = static_cast<double>(batches) * env->num_envs();
  const double steps_per_s = env_steps / elapsed;
  const std::string cpu = cpu_model();
  std::printf("command: %s\n", args.command_line.c_str());
  std::printf("cpu: %s (%d cores online)\n", cpu.c_str(), cpu_count());
  std::string overrides;
  for (const auto& set : args.sets) overrides += (overrides.empty() ? "" : ", ") + set;
  std::printf("scenario %s, envs %d, threads %d, %.3g s, %.0f env steps%s%s\n",
              spec.scenario.c_str(), env->num_envs(), args.threads, elapsed, env_steps,
              overrides.empty() ? "" : ", ", overrides.c_str());
  std::printf("env steps/s: %.4g (one step = all %d agents of one env acting once)\n", steps_per_s,
              spec.n_agents);
  if (args.json) {
    const nlohmann::json result = {{"benchmark", "env"},         {"scenario", spec.scenario},
                                   {"envs", env->num_envs()},    {"threads", args.threads},
                                   {"seconds", elapsed},         {"env_steps", env_steps},
                                   {"steps_per_s", steps_per_s}, {"cpu", cpu},
                                   {"sets", args.sets},          {"command", args.command_line}};
    std::printf("%s\n", result.dump().c_str());
  }
}

}  // namespace

void register_bench_commands(CLI::App& app, CommandContext& ctx) {
  CLI::App* bench = app.add_subcommand("bench", "Throughput benchmarks");
  bench->require_subcommand(1);

  auto args = std::make_shared<BenchEnvArgs>();
  CLI::App* env = bench->add_subcommand("env", "Environment steps per second of a scenario");
  env->add_option("--scenario", args->scenario, "scenario name")->capture_default_str();
  env->add_option("--envs", args->envs, "environments stepped together")
      ->capture_default_str()
      ->check(at_least(1));
  env->add_option("--threads", args->threads, "threads stepping the batch")
      ->capture_default_str()
      ->check(at_least(1));
  env->add_option("--seconds", args->seconds, "measured duration")
      ->capture_default_str()
      ->check(above(0));
  env->add_flag("--json", args->json, "print one JSON object as the last line");
  env->add_option("--set", args->sets,
                  "Override a config field feeding the env options, e.g. env.fidelity=dynamic "
                  "(repeatable)");
  env->callback([args, &app] {
    // The command as it could be typed again, for the benchmark record.
    args->command_line = "cimarl bench env --scenario " + args->scenario + " --envs " +
                         std::to_string(args->envs) + " --threads " +
                         std::to_string(args->threads) + " --seconds " +
                         CLI::detail::to_string(args->seconds);
    for (const auto& set : args->sets) args->command_line += " --set " + set;
    if (args->json) args->command_line += " --json";
    (void)app;
    run_bench_env(*args);
  });

  register_bench_update_command(*bench, ctx);
}

}  // namespace cimarl::cli
