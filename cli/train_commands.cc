// `cimarl train` and `cimarl eval`: single-process training and the evaluation protocol.
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "common/build_info.h"
#include "common/config.h"
#include "common/run_folder.h"
#include "driver/trainer.h"
#include "learner/checkpoint.h"
#include "learner/evaluate.h"

namespace cimarl::cli {
namespace {

std::atomic<bool> g_stop{false};

void on_signal(int /*sig*/) { g_stop.store(true); }

struct TrainArgs {
  std::string config;
  std::string out;
  std::string resume;
  std::vector<std::string> sets;
  int64_t seed = -1;
  int64_t episodes = -1;
  bool no_progress = false;
  bool overwrite = false;
};

struct EvalArgs {
  std::string checkpoint;
  std::vector<std::string> sets;
  int episodes = 1000;
  int64_t seed = 12345;
  bool json = false;
  bool untrained = false;
  std::string controller;
};

std::string default_run_dir(const config::ExperimentConfig& cfg) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&now));
  return "runs/" + cfg.algorithm() + "_" + cfg.scenario() + "_seed" + std::to_string(cfg.seed()) +
         "_" + stamp;
}

config::ExperimentConfig config_of(const proto::Checkpoint& ckpt, const std::string& origin) {
  return parse_config_text(ckpt.config_text(), origin + " (embedded config)");
}

void run_train(const TrainArgs& a, CommandContext& ctx) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  TrainerOptions opt;
  opt.progress = !a.no_progress;
  opt.stop = &g_stop;
  std::unique_ptr<Trainer> trainer;
  std::unique_ptr<RunFolderClaim> claim;  // held until the run ends: one writer per folder
  config::ExperimentConfig cfg;
  if (!a.resume.empty()) {
    if (!a.config.empty()) {
      throw std::invalid_argument("give either CONFIG or --resume DIR, not both");
    }
    if (a.overwrite) throw std::invalid_argument("--overwrite starts a new run: not with --resume");
    if (!std::filesystem::is_directory(a.resume)) {
      throw std::invalid_argument("--resume " + a.resume + ": no such run directory");
    }
    claim = std::make_unique<RunFolderClaim>(a.resume, RunFolderUse::kContinue);
    std::string used;
    const proto::Checkpoint ckpt = read_latest_checkpoint(a.resume, &used);
    cfg = config_of(ckpt, used);
    apply_overrides(cfg, a.sets);
    if (a.episodes >= 0) cfg.mutable_train()->set_episodes(a.episodes);
    validate(cfg, used);
    sim::check_env(cfg, used);
    opt.run_dir = a.resume;
    spdlog::info("resuming {} from {}", a.resume, used);
    trainer = std::make_unique<Trainer>(ckpt, cfg, opt);
  } else {
    if (a.config.empty()) throw std::invalid_argument("CONFIG is required (or --resume DIR)");
    cfg = load_config_file(a.config);
    apply_overrides(cfg, a.sets);
    if (a.seed >= 0) cfg.set_seed(static_cast<uint64_t>(a.seed));
    if (a.episodes >= 0) cfg.mutable_train()->set_episodes(a.episodes);
    validate(cfg, a.config);
    sim::check_env(cfg, a.config);
    opt.run_dir = a.out.empty() ? default_run_dir(cfg) : a.out;
    claim = std::make_unique<RunFolderClaim>(
        opt.run_dir, a.overwrite ? RunFolderUse::kOverwrite : RunFolderUse::kNew);
    if (!claim->moved_to().empty()) {
      spdlog::warn("--overwrite: the run that was in {} moved to {}", opt.run_dir,
                   claim->moved_to());
    }
    spdlog::info("training {} on {} (seed {}) for {} episodes into {}", cfg.algorithm(),
                 cfg.scenario(), cfg.seed(), cfg.train().episodes(), opt.run_dir);
    trainer = std::make_unique<Trainer>(cfg, opt);
  }
  record_build(opt.run_dir, a.resume.empty() ? "train" : "train --resume");
  trainer->run(cfg.train().episodes());
  std::printf("run %s: %lld episodes, %lld env steps, %lld updates; checkpoint in %s\n",
              opt.run_dir.c_str(), static_cast<long long>(trainer->episodes()),
              static_cast<long long>(trainer->env_steps()),
              static_cast<long long>(trainer->algorithm().updates()),
              checkpoint_dir(opt.run_dir).c_str());
  ctx.exit_code = g_stop.load() ? 130 : 0;
}

// `eval --set`: the checkpoint's config with env.* fields changed (e.g. env.fidelity=dynamic,
// a policy trained on planar evaluated on the dynamic robot). Other fields would change the
// networks' shapes, the algorithm or the task the checkpoint was trained for: refused.
config::ExperimentConfig with_eval_overrides(const config::ExperimentConfig& trained,
                                             const std::vector<std::string>& sets,
                                             const std::string& origin) {
  config::ExperimentConfig cfg = trained;
  for (const std::string& set : sets) {
    const std::string field = set.substr(0, set.find('='));
    if (field.rfind("env.", 0) != 0) {
      throw ConfigError("--set " + set + ": field " + field +
                        " cannot be changed at evaluation (it is part of what the checkpoint "
                        "was trained as: shapes, algorithm, task); only env.* fields can");
    }
    apply_override(cfg, set);
  }
  const std::string where = origin + " with --set";
  validate(cfg, where);
  sim::check_env(cfg, where);
  const sim::EnvSpec before = sim::scenario_spec(trained), after = sim::scenario_spec(cfg);
  if (before.n_agents != after.n_agents || before.obs_dim != after.obs_dim ||
      before.act_dim != after.act_dim) {
    throw ConfigError(where +
                      ": the env overrides change the observation or action shapes "
                      "of scenario '" +
                      cfg.scenario() + "'");
  }
  return cfg;
}

void run_eval(const EvalArgs& a, CommandContext& ctx) {
  std::string used;
  const proto::Checkpoint ckpt = read_checkpoint_or_run(a.checkpoint, &used);
  const config::ExperimentConfig cfg = with_eval_overrides(config_of(ckpt, used), a.sets, used);
  const sim::EnvSpec spec = sim::scenario_spec(cfg);  // shapes only: no world is built
  // --untrained: the networks as the run started them (the config's seed, nothing loaded),
  // the baseline a trained policy is compared with on the same test episodes.
  auto algorithm = make_algorithm(cfg, TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim});
  if (!a.untrained && a.controller.empty()) algorithm->load(ckpt.learner());
  const sim::ControllerFn controller =
      a.controller.empty() ? sim::ControllerFn{} : sim::make_controller(a.controller, spec);
  const EvalResult r = evaluate(cfg, algorithm->policy().block(), a.episodes,
                                static_cast<uint64_t>(a.seed), {}, controller, a.controller);
  if (!a.controller.empty()) {
    std::printf("controller %s on %s (the test episodes of %s; no policy)\n", a.controller.c_str(),
                cfg.scenario().c_str(), used.c_str());
  } else if (a.untrained) {
    std::printf("untrained policy of %s (%s on %s, seed %llu, initial weights)\n", used.c_str(),
                cfg.algorithm().c_str(), cfg.scenario().c_str(),
                static_cast<unsigned long long>(cfg.seed()));
  } else {
    std::printf("checkpoint %s (%s on %s, %lld training episodes)\n", used.c_str(),
                cfg.algorithm().c_str(), cfg.scenario().c_str(),
                static_cast<long long>(ckpt.episodes()));
  }
  for (const std::string& set : a.sets) std::printf("evaluated with --set %s\n", set.c_str());
  std::printf("eval over %d episodes (seed %lld, no exploration): %s\n", r.episodes,
              static_cast<long long>(a.seed), describe_metrics(r).c_str());
  if (a.json) std::printf("%s\n", to_json(r).c_str());
  ctx.exit_code = 0;
}

}  // namespace

void register_train_commands(CLI::App& app, CommandContext& ctx) {
  auto targs = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand("train", "Train in one process (deterministic for a seed)");
  train->add_option("config", targs->config, "Experiment config (configs/*.pbtxt)");
  train->add_option("--seed", targs->seed, "Run seed (overrides the config's)")->check(at_least(0));
  train->add_option("--out", targs->out,
                    "Run directory, missing or empty (default "
                    "runs/<algo>_<scenario>_seed<S>_<time>); locked while the run writes it");
  train->add_option("--set", targs->sets, "Override a config field: field.path=value (repeatable)");
  train->add_option("--episodes", targs->episodes, "Training episodes (overrides train.episodes)")
      ->check(at_least(1));
  train->add_option("--resume", targs->resume,
                    "Continue the run in this directory from its latest checkpoint");
  train->add_flag("--overwrite", targs->overwrite,
                  "Start a new run in --out even if it holds one: the old run is moved aside to "
                  "<out>.old-<time> (without it a non-empty --out is refused)");
  train->add_flag("--no-progress", targs->no_progress, "No live progress line");
  train->callback([targs, &ctx] { run_train(*targs, ctx); });

  auto eargs = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand("eval", "Evaluate a checkpoint (exploration off)");
  eval->add_option("checkpoint", eargs->checkpoint,
                   "Checkpoint file, or a run directory (its latest checkpoint)")
      ->required();
  eval->add_option("--episodes", eargs->episodes, "Test episodes")
      ->capture_default_str()
      ->check(at_least(1));
  eval->add_option("--seed", eargs->seed, "Seed of the test episodes")
      ->capture_default_str()
      ->check(at_least(0));
  eval->add_option("--set", eargs->sets,
                   "Override an env field of the checkpoint's config, e.g. env.fidelity=dynamic "
                   "(repeatable; other fields are refused)");
  eval->add_flag("--json", eargs->json, "Last line: one JSON object with the results");
  eval->add_flag("--untrained", eargs->untrained,
                 "Evaluate the run's initial policy instead (the checkpoint's config and seed, "
                 "no weights loaded): the baseline for the same test episodes");
  eval->add_option("--controller", eargs->controller,
                   "Evaluate a hand-written controller of the scenario instead of a policy, on "
                   "the same test episodes (turtlebot3_nav: heading)")
      ->excludes("--untrained");
  eval->callback([eargs, &ctx] { run_eval(*eargs, ctx); });
}

}  // namespace cimarl::cli
