// `cimarl sim replay` (parity with the recorded Python MPE) and `cimarl demo` (a random
// policy in a particle scenario).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "common/random.h"
#include "sim/env.h"
#include "sim/particle/reference_replay.h"

namespace cimarl::cli {

namespace {

struct ReplayArgs {
  std::string reference;
  double tolerance = 1e-6;
};

int run_replay(const ReplayArgs& args) {
  if (!(args.tolerance >= 0.0)) throw std::invalid_argument("--tolerance must be >= 0");
  const auto cases = sim::particle::load_reference(args.reference);
  const auto reports = sim::particle::replay_reference(cases);
  double worst = 0.0;
  bool counts_agree = true;
  for (size_t c = 0; c < reports.size(); ++c) {
    const auto& r = reports[c];
    std::printf(
        "case %zu (%s): steps %d, max_abs pos %.3g vel %.3g obs %.3g reward %.3g sum_min_dist "
        "%.3g, collisions/occupied %s\n",
        c, r.kind.empty() ? "-" : r.kind.c_str(), r.steps, r.pos, r.vel, r.obs, r.reward,
        r.sum_min_dist,
        r.count_mismatches == 0 ? "agree"
                                : (std::to_string(r.count_mismatches) + " steps differ").c_str());
    worst = std::max(worst, r.max_abs_error());
    counts_agree &= r.count_mismatches == 0;
  }
  const bool pass = worst <= args.tolerance && counts_agree;
  std::printf("cases %zu, max_abs_error %.3g, tolerance %.3g, %s\n", reports.size(), worst,
              args.tolerance, pass ? "PASS" : "FAIL");
  return pass ? 0 : 1;
}

struct DemoArgs {
  std::string scenario = "sparse_spread";
  int envs = 64;
  int episodes = 200;
  uint64_t seed = 1;
};

void run_demo(const DemoArgs& args) {
  if (args.envs < 1) throw std::invalid_argument("--envs must be >= 1");
  if (args.episodes < 1) throw std::invalid_argument("--episodes must be >= 1");
  sim::EnvOptions options;
  options.scenario = args.scenario;
  options.num_envs = args.envs;
  options.seed = args.seed;
  auto env = sim::make_env(options);
  const sim::EnvSpec& spec = env->spec();
  const int m = env->num_envs();
  const size_t act = static_cast<size_t>(spec.act_dim);
  std::vector<float> actions(static_cast<size_t>(spec.n_agents) * m * act);
  // The policy's own stream, apart from the envs' streams 0..envs-1.
  Rng policy = Rng::derive(args.seed, uint64_t{1} << 40);
  std::vector<double> episode_return(static_cast<size_t>(m), 0.0);
  const size_t n_metrics = spec.metric_names.size();
  double sum_return = 0;
  std::vector<double> sum_metrics(n_metrics, 0.0);
  int64_t finished = 0, completed = 0, env_steps = 0;  // averaged / all that ended
  const auto start = std::chrono::steady_clock::now();
  while (finished < args.episodes) {
    // Random one-hot actions: the uniform policy over the 5 discrete moves.
    std::fill(actions.begin(), actions.end(), 0.0f);
    for (size_t i = 0; i < actions.size(); i += act) actions[i + policy.below(act)] = 1.0f;
    env->step(actions.data());
    env_steps += m;
    for (int e = 0; e < m; ++e) {
      episode_return[static_cast<size_t>(e)] += env->rewards()[e];  // agent 0: rewards are shared
      if (!env->episode_done()[e]) continue;
      ++completed;
      if (finished < args.episodes) {
        sum_return += episode_return[static_cast<size_t>(e)];
        for (size_t k = 0; k < n_metrics; ++k) {
          sum_metrics[k] += env->metrics()[static_cast<size_t>(e) * n_metrics + k];
        }
        ++finished;
      }
      episode_return[static_cast<size_t>(e)] = 0.0;
    }
    env->reset_done();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double n = static_cast<double>(finished);
  std::printf(
      "scenario %s (%d agents, episode length %d), envs %d, seed %llu, random one-hot policy\n",
      spec.scenario.c_str(), spec.n_agents, spec.episode_length, m,
      static_cast<unsigned long long>(args.seed));
  // Envs step together, so the last step can end more episodes than asked for; the means
  // are over the first `finished` of them.
  std::printf("episodes %lld (%lld ended), env steps %lld, %.3g s, %.3g steps/s\n",
              static_cast<long long>(finished), static_cast<long long>(completed),
              static_cast<long long>(env_steps), seconds,
              static_cast<double>(env_steps) / std::max(seconds, 1e-9));
  std::printf("mean over %lld episodes: return %.4f", static_cast<long long>(finished),
              sum_return / n);
  for (size_t k = 0; k < n_metrics; ++k) {
    std::printf(", %s %.4f", spec.metric_names[k].c_str(), sum_metrics[k] / n);
  }
  std::printf(" (at the last step)\n");
}

}  // namespace

void register_sim_commands(CLI::App& app, CommandContext& ctx) {
  CLI::App* sim = app.add_subcommand("sim", "Particle-world simulator tools");
  sim->require_subcommand(1);

  auto replay_args = std::make_shared<ReplayArgs>();
  CLI::App* replay = sim->add_subcommand(
      "replay", "Replay episodes recorded from the Python MPE and compare step by step");
  replay->add_option("--reference", replay_args->reference, "reference JSON file")->required();
  replay->add_option("--tolerance", replay_args->tolerance, "largest absolute error to pass")
      ->capture_default_str()
      ->check(at_least_real(0));
  replay->callback([replay_args, &ctx] { ctx.exit_code = run_replay(*replay_args); });

  auto demo_args = std::make_shared<DemoArgs>();
  CLI::App* demo =
      app.add_subcommand("demo", "Run a random policy in a particle scenario and report it");
  std::string names;
  for (const std::string& name : sim::scenario_names()) names += (names.empty() ? "" : ", ") + name;
  demo->add_option("--scenario", demo_args->scenario, "one of: " + names)->capture_default_str();
  demo->add_option("--envs", demo_args->envs, "environments stepped together")
      ->capture_default_str()
      ->check(at_least(1));
  demo->add_option("--episodes", demo_args->episodes, "episodes to finish")
      ->capture_default_str()
      ->check(at_least(1));
  demo->add_option("--seed", demo_args->seed, "run seed")
      ->capture_default_str()
      ->check(at_least(0));
  demo->callback([demo_args] { run_demo(*demo_args); });
}

}  // namespace cimarl::cli
