// A one-host distributed run (`cimarl launch`, cli/launch.cc): replay, learner and K workers
// as child processes of this binary over DDS, supervised (distributed/supervisor.h), their
// Status messages on a board (distributed/status_board.h) written to <run>/status.jsonl every
// second, one progress line. The final evaluation is cli/launch.cc's.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "common/config.h"

namespace cimarl {

// Exit status of a run stopped because a child failed more than max_restarts times.
constexpr int kLaunchGivenUpExitCode = 3;
// Longest --grace: a stop must end even if a child ignores SIGTERM.
constexpr double kMaxGraceS = 300;
// --hang-timeout must exceed this many status periods (dds.status_period_ms).
constexpr int kMinHangTimeoutPeriods = 3;

// What the supervisor does beyond the config (the flags of `cimarl launch`, checked there).
struct LaunchOptions {
  int workers = 1;
  double grace_s = 10;  // SIGTERM -> SIGKILL at a stop (at most kMaxGraceS)
  int max_participants = 32;
  bool no_progress = false;
  // Supervision: a child that dies is started again after restart_delay_s, doubling with each
  // failure within restart_window_s up to restart_delay_max_s; more than max_restarts failures
  // within the window give up on it and stop the run.
  int max_restarts = 5;
  double restart_window_s = 60;
  double restart_delay_s = 0.5;
  double restart_delay_max_s = 10;
  // Watchdog: a child whose last Status is older than hang_timeout_s (busy_timeout_s while
  // it says it is busy restoring, saving or evaluating, and before its first Status) is
  // killed (SIGKILL) and restarted under the rules above. 0 turns the watchdog off.
  double hang_timeout_s = 10;
  double busy_timeout_s = 120;
  std::string secure;  // security directory (absolute), empty: no DDS Security
  // Each child's log (<run>/logs/<name>.log) is rotated to <name>.log.1 past this size.
  double log_max_mb = 64;
};

// How a launch ended, from the last line of status.jsonl.
struct LaunchOutcome {
  int exit_code = 0;  // 0 (episodes reached), 130 (stopped), kLaunchGivenUpExitCode
  uint64_t episodes = 0, env_steps = 0;
  int worker_restarts = 0;
};

// Runs replay, learner and options.workers workers in `run_dir` (made if missing) with
// `cfg` (validated, run id set) until the workers' episodes reach cfg.train.episodes or
// `stop` turns true, then stops them in order (workers; learner and replay together once
// replay has stored what the workers sent, bounded). A child given up on is named, with its
// last log line, on stderr.
LaunchOutcome run_launcher(const LaunchOptions& options, const config::ExperimentConfig& cfg,
                           const std::string& run_dir, const std::atomic<bool>& stop);

}  // namespace cimarl
