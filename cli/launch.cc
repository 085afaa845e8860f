// `cimarl launch CONFIG`: the flags, checked before anything starts, then the run
// (distributed/launcher.h) with replay, learner and K workers on this host over loopback DDS
// (or --dds-config), then the evaluation of its final checkpoint.
#include "cli/launch.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "cli/flag_checks.h"
#include "cli/secure_option.h"
#include "common/build_info.h"
#include "common/config.h"
#include "common/dds/allocator.h"
#include "common/dds/dds_config.h"
#include "common/files.h"
#include "common/run_folder.h"
#include "distributed/launcher.h"
#include "distributed/service_context.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"
#include "learner/evaluate.h"
#include "sim/env.h"

namespace cimarl::cli {
namespace {

std::atomic<bool> g_launch_stop{false};
void on_launch_signal(int /*sig*/) { g_launch_stop.store(true); }

// The flags of `cimarl launch`: the config and how to change it, the final evaluation's,
// then the run's.
struct LaunchArgs : LaunchOptions {
  int eval_episodes = 1000;
  int64_t eval_seed = 12345;
  std::string config;
  std::string out;
  std::vector<std::string> sets;
  std::string dds_config;
  int domain = -1;
  std::string run_id;
  int64_t episodes = -1;
  bool overwrite = false;
};

std::string default_launch_dir(const config::ExperimentConfig& cfg) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&now));
  return "runs/launch_" + cfg.algorithm() + "_" + cfg.scenario() + "_seed" +
         std::to_string(cfg.seed()) + "_" + stamp;
}

// Throws when `run_dir` holds the config of another experiment (algorithm, scenario, seed,
// env or network differ): the learner would resume its checkpoints into this one.
void refuse_another_experiment(const std::string& run_dir, const config::ExperimentConfig& cfg) {
  const std::string path = run_dir + "/config.pbtxt";
  if (!std::filesystem::exists(std::filesystem::symlink_status(path))) return;
  require_inside(run_dir, path);
  const config::ExperimentConfig old = load_config_file(path);
  std::string differs;
  if (old.algorithm() != cfg.algorithm()) {
    differs = "algorithm " + old.algorithm();
  } else if (old.scenario() != cfg.scenario()) {
    differs = "scenario " + old.scenario();
  } else if (old.seed() != cfg.seed()) {
    differs = "seed " + std::to_string(old.seed());
  } else if (old.env().SerializeAsString() != cfg.env().SerializeAsString()) {
    differs = "env";
  } else if (old.network().SerializeAsString() != cfg.network().SerializeAsString()) {
    differs = "network";
  }
  if (!differs.empty()) {
    throw std::invalid_argument(run_dir + ": holds a run of another experiment (" + path + ": " +
                                differs + "); pass --overwrite to move it aside to " + run_dir +
                                ".old-<time>, or another --out");
  }
}

// The run's latest checkpoint over --eval-episodes test episodes (no exploration); the last
// line printed is the JSON of `cimarl eval --json`.
void evaluate_final_checkpoint(const LaunchArgs& a, const config::ExperimentConfig& cfg,
                               const std::string& run_dir, const LaunchOutcome& run) {
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(run_dir, &used);
  auto algorithm = make_algorithm(cfg, make_service_context(cfg).layout);
  algorithm->load(ckpt.learner());
  const EvalResult r = evaluate(cfg, algorithm->policy().block(), a.eval_episodes,
                                static_cast<uint64_t>(a.eval_seed));
  std::printf(
      "run %s: %llu episodes, %llu env steps, %lld updates, %d worker restarts; "
      "checkpoint %s\n",
      run_dir.c_str(), static_cast<unsigned long long>(run.episodes),
      static_cast<unsigned long long>(run.env_steps), static_cast<long long>(algorithm->updates()),
      run.worker_restarts, used.c_str());
  std::printf("eval over %d episodes (seed %lld, no exploration): %s\n", r.episodes,
              static_cast<long long>(a.eval_seed), describe_metrics(r).c_str());
  std::printf("%s\n", to_json(r).c_str());
  std::fflush(stdout);
}

void run_launch(const LaunchArgs& a, CommandContext& ctx) {
  dds::configure_allocator_for_dds();
  std::signal(SIGINT, on_launch_signal);
  std::signal(SIGTERM, on_launch_signal);
  config::ExperimentConfig cfg = load_config_file(a.config);
  apply_overrides(cfg, a.sets);
  if (a.episodes >= 0) cfg.mutable_train()->set_episodes(a.episodes);
  if (a.domain >= 0) cfg.mutable_dds()->set_domain(a.domain);
  if (!a.dds_config.empty()) {
    cfg.mutable_dds()->set_config_file(std::filesystem::absolute(a.dds_config).string());
  }
  if (!a.run_id.empty()) cfg.mutable_dds()->set_run_id(a.run_id);
  if (cfg.dds().run_id().empty()) cfg.mutable_dds()->set_run_id(generate_run_id(cfg));
  validate(cfg, a.config);
  sim::check_env(cfg, a.config);
  if (a.workers < 1 || a.workers + 3 > a.max_participants) {
    throw std::invalid_argument("--workers must be in 1.." +
                                std::to_string(a.max_participants - 3) + " (--max-participants " +
                                std::to_string(a.max_participants) + "), got " +
                                std::to_string(a.workers));
  }
  if (a.restart_delay_max_s < a.restart_delay_s) {
    throw std::invalid_argument(
        "--restart-delay-max (" + CLI::detail::to_string(a.restart_delay_max_s) +
        ") must be >= --restart-delay (" + CLI::detail::to_string(a.restart_delay_s) + ")");
  }
  const double status_period_s = cfg.dds().status_period_ms() / 1000.0;
  if (a.hang_timeout_s > 0 && a.hang_timeout_s <= kMinHangTimeoutPeriods * status_period_s) {
    throw std::invalid_argument(
        "--hang-timeout (" + CLI::detail::to_string(a.hang_timeout_s) + " s) must be above " +
        std::to_string(kMinHangTimeoutPeriods) + " status periods (dds.status_period_ms " +
        std::to_string(cfg.dds().status_period_ms()) + "), or 0 for no watchdog");
  }
  if (a.hang_timeout_s > a.busy_timeout_s) {
    throw std::invalid_argument("--busy-timeout (" + CLI::detail::to_string(a.busy_timeout_s) +
                                ") must be >= --hang-timeout (" +
                                CLI::detail::to_string(a.hang_timeout_s) + ")");
  }
  LaunchArgs checked = a;
  if (!a.secure.empty()) {
    checked.secure = std::filesystem::absolute(a.secure).string();
    check_security_dir(checked.secure, {"replay", "learner", "worker", "launcher"});
  }
  const std::string run_dir =
      std::filesystem::absolute(a.out.empty() ? default_launch_dir(cfg) : a.out).string();
  // The roles continue a run they find in --out (its checkpoints, its replay snapshot): only
  // the same experiment's. The claim's lock is held until the launch ends.
  if (!a.overwrite) refuse_another_experiment(run_dir, cfg);
  const RunFolderClaim claim(run_dir,
                             a.overwrite ? RunFolderUse::kOverwrite : RunFolderUse::kContinue);
  if (!claim.moved_to().empty()) {
    spdlog::warn("--overwrite: the run that was in {} moved to {}", run_dir, claim.moved_to());
  }
  record_build(run_dir, "launch");
  const LaunchOutcome run = run_launcher(checked, cfg, run_dir, g_launch_stop);
  ctx.exit_code = run.exit_code;
  if (run.exit_code != kLaunchGivenUpExitCode) evaluate_final_checkpoint(a, cfg, run_dir, run);
}

}  // namespace

void register_launch_command(CLI::App& app, CommandContext& ctx) {
  auto a = std::make_shared<LaunchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "launch",
      "Distributed training on this host: replay, learner and K workers as processes over DDS "
      "(built-in loopback configuration unless --dds-config); restarts children that die (with "
      "a growing delay; gives up and stops the run, exit code 3, after --max-restarts failures "
      "of one child within --restart-window), "
      "writes <out>/status.jsonl every second, stops on Ctrl-C/SIGTERM or after --episodes, "
      "then evaluates the final checkpoint (last line: the JSON of `cimarl eval --json`)");
  cmd->add_option("config", a->config, "Experiment config (configs/*.pbtxt)")->required();
  cmd->add_option("--workers", a->workers, "Rollout worker processes")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--out", a->out,
                  "Run directory (default runs/launch_<algo>_<scenario>_seed<S>_<time>); a run "
                  "of the same experiment in it is continued, another's refused; locked while "
                  "the launch runs");
  cmd->add_flag("--overwrite", a->overwrite,
                "Start a new run in --out: a run already in it is moved aside to "
                "<out>.old-<time>");
  cmd->add_option("--episodes", a->episodes,
                  "Episodes of the run (default train.episodes): each worker steps its share "
                  "and stops, the run stops when they are done. A worker steps rollout.envs "
                  "environments at once, so with rollout.envs > 1 each may end up to envs - 1 "
                  "over; a restarted worker steps its share again")
      ->check(at_least(1));
  cmd->add_option("--set", a->sets, "Override a config field: field.path=value (repeatable)");
  cmd->add_option("--dds-config", a->dds_config,
                  "Cyclone XML configuration (default: CYCLONEDDS_URI, else built-in loopback)");
  cmd->add_option("--domain", a->domain, "DDS domain id 0..232 (default: the config's dds.domain)")
      ->check(in_range(0, dds::kMaxDomainId));
  cmd->add_option("--run-id", a->run_id,
                  "Run id (default: the config's dds.run_id, else generated)");
  cmd->add_option("--eval-episodes", a->eval_episodes, "Episodes of the final evaluation")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_option("--eval-seed", a->eval_seed, "Seed of the final evaluation")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--grace", a->grace_s, "Seconds between SIGTERM and SIGKILL at a stop")
      ->capture_default_str()
      ->check(in_real_range(0.01, kMaxGraceS));
  cmd->add_option("--hang-timeout", a->hang_timeout_s,
                  "Watchdog: a child whose last status is older than this many seconds is "
                  "killed (SIGKILL) and restarted like one that died; more than " +
                      std::to_string(kMinHangTimeoutPeriods) +
                      " status periods (dds.status_period_ms); 0: no watchdog")
      ->capture_default_str()
      ->check(in_real_range(0, 3600));
  cmd->add_option("--busy-timeout", a->busy_timeout_s,
                  "The watchdog's bound instead of --hang-timeout while a child says it is busy "
                  "(restoring a snapshot or checkpoint, saving one, evaluating) and before its "
                  "first status, seconds")
      ->capture_default_str()
      ->check(in_real_range(1, 86400));
  cmd->add_option("--max-participants", a->max_participants,
                  "MaxAutoParticipantIndex of the built-in loopback configuration")
      ->capture_default_str()
      ->check(in_range(4, dds::kMaxParticipants));
  cmd->add_option("--max-restarts", a->max_restarts,
                  "A child that dies more often than this within --restart-window is given up: "
                  "the run stops, naming it and its last log line (exit code 3)")
      ->capture_default_str()
      ->check(at_least(0));
  cmd->add_option("--restart-window", a->restart_window_s,
                  "Seconds over which --max-restarts counts a child's failures")
      ->capture_default_str()
      ->check(above(0));
  cmd->add_option("--restart-delay", a->restart_delay_s,
                  "Seconds before a dead child is started again; doubles with each failure "
                  "within --restart-window")
      ->capture_default_str()
      ->check(above(0));
  cmd->add_option("--restart-delay-max", a->restart_delay_max_s,
                  "Longest delay before a restart, seconds")
      ->capture_default_str()
      ->check(above(0));
  cmd->add_option("--log-max-mb", a->log_max_mb,
                  "Each child's log (<out>/logs/<child>.log) is renamed to <child>.log.1 past "
                  "this many MB and a new one begun, so a flood of log lines cannot fill the "
                  "disk; 0: never")
      ->capture_default_str()
      ->check(in_real_range(0, 1e6));
  cmd->add_flag("--no-progress", a->no_progress, "No live progress line");
  add_secure_option(cmd, a->secure);  // children: their role's identity; launcher: launcher/
  cmd->callback([a, &ctx] { run_launch(*a, ctx); });
}

}  // namespace cimarl::cli
