// `cimarl launch`'s run (cli/launch.cc parses and checks the flags and evaluates the final
// checkpoint): the children under a Supervisor, their statuses on a StatusBoard, one
// progress line, status.jsonl every second, and the stop in order (workers, learner and
// replay).
#include "distributed/launcher.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "common/dds/dds_log.h"
#include "common/dds/endpoint.h"
#include "common/dds/participant.h"
#include "common/files.h"
#include "common/process.h"
#include "distributed/service_context.h"
#include "distributed/status_board.h"
#include "distributed/supervisor.h"
#include "sim/env.h"

namespace cimarl {
namespace {

// A number as a flag's value, without losing digits.
std::string flag_number(double x) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

double unix_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

SupervisorOptions supervisor_options(const LaunchOptions& o, const std::string& run_dir) {
  SupervisorOptions s;
  s.restart = {o.max_restarts, o.restart_window_s, o.restart_delay_s, o.restart_delay_max_s};
  s.watchdog = {o.hang_timeout_s, o.busy_timeout_s};
  s.grace_s = o.grace_s;
  s.log_dir = run_dir + "/logs";
  return s;
}

std::vector<uint32_t> worker_ids(int workers) {
  std::vector<uint32_t> ids;
  ids.reserve(static_cast<size_t>(std::max(workers, 0)));
  for (int k = 0; k < workers; ++k) ids.push_back(static_cast<uint32_t>(k));
  return ids;
}

class Launcher {
 public:
  Launcher(LaunchOptions options, config::ExperimentConfig cfg, std::string run_dir,
           const std::atomic<bool>& stop)
      : options_(std::move(options)),
        cfg_(std::move(cfg)),
        run_dir_(std::move(run_dir)),
        stop_(stop),
        exe_(self_exe()),
        config_path_(run_dir_ + "/config.pbtxt"),
        ctx_(make_service_context(cfg_)),
        supervisor_(supervisor_options(options_, run_dir_),
                    [this](const SupervisedChild& c) { return child_argv(c); }),
        board_(ctx_.metric_names, static_cast<size_t>(cfg_.limits().max_status_sources()),
               worker_ids(options_.workers)) {}

  LaunchOutcome run();

 private:
  std::vector<std::string> child_argv(const SupervisedChild& c) const;
  void take_statuses();
  void read_replay_report();
  StatusLine status_line() const;
  void write_children_file() const;
  void print_progress(const StatusLine& s, bool final_line);
  std::vector<SupervisedChild*> children_of(const std::string& role);

  LaunchOptions options_;
  config::ExperimentConfig cfg_;
  std::string run_dir_;
  const std::atomic<bool>& stop_;
  std::string exe_;
  std::string config_path_;
  ServiceContext ctx_;
  Supervisor supervisor_;
  StatusBoard board_;
  sim::EnvSpec scenario_spec_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<cimarl_msg_Status>> status_reader_;
  dds::DropCounter drops_{"launcher"};
  double start_s_ = 0;
  double start_unix_s_ = 0;
  double last_progress_s_ = 0;
  uint64_t last_env_steps_ = 0;
  uint64_t last_updates_ = 0;
};

std::vector<std::string> Launcher::child_argv(const SupervisedChild& c) const {
  std::vector<std::string> argv = {exe_,
                                   "--log-max-mb",
                                   flag_number(options_.log_max_mb),
                                   c.role,
                                   config_path_,
                                   "--domain",
                                   std::to_string(cfg_.dds().domain()),
                                   "--max-participants",
                                   std::to_string(options_.max_participants)};
  if (!cfg_.dds().config_file().empty()) {
    argv.emplace_back("--dds-config");
    argv.push_back(cfg_.dds().config_file());
  }
  if (!options_.secure.empty()) {  // each child uses its own role's identity
    argv.emplace_back("--secure");
    argv.push_back(options_.secure);
  }
  if (c.role == "worker") {
    argv.emplace_back("--worker-id");
    argv.push_back(std::to_string(c.worker_id));
    argv.emplace_back("--incarnation");
    argv.push_back(std::to_string(c.restarts));
    // Its share of the run's episodes, so the run stops at the count asked for.
    const int64_t total = cfg_.train().episodes(), workers = options_.workers;
    argv.emplace_back("--max-episodes");
    argv.push_back(std::to_string(total / workers + (c.worker_id < total % workers ? 1 : 0)));
  }
  argv.emplace_back("--out");  // every role: the learner and replay keep their state there,
  argv.push_back(run_dir_);    // workers their TensorBoard events (tb/worker<id>/)
  return argv;
}

void Launcher::write_children_file() const {
  nlohmann::json j;
  j["launcher"] = getpid();
  nlohmann::json workers = nlohmann::json::array();
  for (const SupervisedChild& c : supervisor_.children()) {
    if (c.role == "worker") {
      workers.push_back(c.running ? c.pid : -1);
    } else {
      j[c.role] = c.running ? c.pid : -1;
    }
  }
  j["workers"] = workers;
  write_file_atomic(run_dir_ + "/children.json", j.dump() + "\n");
}

void Launcher::take_statuses() {
  const double now = monotonic_seconds();
  status_reader_->take([&](const cimarl_msg_Status& m) {
    if (!accept_status(ctx_, m, drops_)) return;
    supervisor_.heard(m.process_id, m.role, m.busy, now);  // the watchdog's heartbeat
    board_.record(m, now, drops_);
  });
}

void Launcher::read_replay_report() {
  // Written by this launch's replay (not one left by an earlier launch in the folder).
  if (const auto seen =
          read_replay_worker_report(run_dir_ + "/replay_workers.json", start_unix_s_)) {
    board_.replay_saw(*seen);
  }
}

StatusLine Launcher::status_line() const {
  const dds::DdsLogCounts own = dds::dds_log_counts();
  StatusLine s =
      board_.line(monotonic_seconds(), drops_, own.handshakes_refused, own.permissions_refused);
  s.time_s = monotonic_seconds() - start_s_;
  for (const SupervisedChild& c : supervisor_.children()) {
    const int64_t pid = c.running ? c.pid : -1;
    if (c.role == "worker") {
      s.worker_restarts += c.restarts;
      s.worker_pids.push_back(pid);
    } else if (c.role == "replay") {
      s.replay_restarts = c.restarts;
      s.replay_pid = pid;
    } else {
      s.learner_restarts = c.restarts;
      s.learner_pid = pid;
    }
  }
  return s;
}

void Launcher::print_progress(const StatusLine& s, bool final_line) {
  if (options_.no_progress && !final_line) return;
  const double now = monotonic_seconds();
  const double dt = std::max(1e-9, now - last_progress_s_);
  const double sps = (s.env_steps >= last_env_steps_ ? s.env_steps - last_env_steps_ : 0) / dt;
  const double ups = (s.updates >= last_updates_ ? s.updates - last_updates_ : 0) / dt;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const int index = sim::metric_index(scenario_spec_, cfg_.train().progress_metric(),
                                      "train.progress_metric", "launch");
  const std::string shown = index >= 0 ? scenario_spec_.metric_names[index] : "";
  double shown_value = 0;
  for (const auto& [name, mean] : s.episode_metrics) {
    if (name == shown) shown_value = mean;
  }
  std::fprintf(stderr,
               "%s[launch] ep %llu/%lld | %.0f steps/s | %.1f upd/s | lag p50 %llu p90 %llu | "
               "replay %llu | return %.2f | %s %.2f | restarts %d/%d/%d%s",
               tty ? "\r" : "", static_cast<unsigned long long>(s.episodes),
               static_cast<long long>(cfg_.train().episodes()), sps, ups,
               static_cast<unsigned long long>(s.policy_lag.p50),
               static_cast<unsigned long long>(s.policy_lag.p90),
               static_cast<unsigned long long>(s.replay_size), s.episode_return,
               shown.empty() ? "-" : shown.c_str(), shown_value, s.worker_restarts,
               s.replay_restarts, s.learner_restarts, (final_line || !tty) ? "\n" : "   ");
  std::fflush(stderr);
  last_progress_s_ = now;
  last_env_steps_ = s.env_steps;
  last_updates_ = s.updates;
}

std::vector<SupervisedChild*> Launcher::children_of(const std::string& role) {
  std::vector<SupervisedChild*> out;
  for (SupervisedChild& c : supervisor_.children()) {
    if (c.role == role) out.push_back(&c);
  }
  return out;
}

LaunchOutcome Launcher::run() {
  make_dirs(run_dir_ + "/logs");
  write_file_atomic(config_path_, to_text(cfg_));
  scenario_spec_ = sim::scenario_spec(cfg_);
  // What the replay starts from, so that its per-worker counts say what this launch sent.
  board_.set_replay_start(read_snapshot_worker_counts(run_dir_ + "/replay_service.snapshot"));
  dds::ParticipantOptions po;
  po.domain_id = cfg_.dds().domain();
  po.config_file = cfg_.dds().config_file();
  po.max_participants = options_.max_participants;
  po.security_dir = options_.secure;
  po.security_role = "launcher";
  participant_ = std::make_unique<dds::Participant>(po);
  status_reader_ = std::make_unique<dds::Reader<cimarl_msg_Status>>(
      *participant_, reader_options(cfg_, dds::TopicKind::kStatus));
  spdlog::info("launch: run {} in {} on domain {} ({}), {} workers, until {} episodes",
               ctx_.identity.run_id, run_dir_, po.domain_id, participant_->domain().config().source,
               options_.workers, cfg_.train().episodes());

  supervisor_.add("replay", "replay");
  supervisor_.add("learner", "learner");
  for (int k = 0; k < options_.workers; ++k) {
    supervisor_.add("worker" + std::to_string(k), "worker", static_cast<uint32_t>(k));
  }
  supervisor_.on_change([this] { write_children_file(); });
  start_s_ = last_progress_s_ = monotonic_seconds();
  start_unix_s_ = unix_seconds();
  supervisor_.start_all(start_s_);

  const std::string jsonl_path = run_dir_ + "/status.jsonl";
  const int jsonl_fd =
      open(jsonl_path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  std::FILE* jsonl = jsonl_fd < 0 ? nullptr : fdopen(jsonl_fd, "a");
  if (jsonl == nullptr) {
    throw std::runtime_error(jsonl_path + ": cannot open: " + std::strerror(errno));
  }
  double next_line = monotonic_seconds() + 1.0;
  bool reached = false;
  auto write_line = [&](bool final_line) {
    read_replay_report();
    StatusLine s = status_line();
    if (std::fprintf(jsonl, "%s\n", to_json(s).dump().c_str()) < 0 || std::fflush(jsonl) != 0) {
      throw std::runtime_error(jsonl_path + ": write failed: " + std::strerror(errno));
    }
    print_progress(s, final_line);
    return s;
  };
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    take_statuses();
    supervisor_.supervise(monotonic_seconds());
    if (supervisor_.given_up() != nullptr) break;
    if (monotonic_seconds() >= next_line) {
      write_line(false);
      next_line += 1.0;
    }
    if (board_.episodes() >= static_cast<uint64_t>(cfg_.train().episodes())) {
      reached = true;
      break;
    }
  }
  const SupervisedChild* given_up = supervisor_.given_up();
  std::fprintf(stderr, "\n");
  spdlog::info("launch: {}; stopping workers, then learner and replay together",
               reached ? "episodes reached"
                       : (given_up != nullptr ? given_up->name + " given up" : "stop requested"));
  const std::vector<SupervisedChild*> workers = children_of("worker");
  const std::vector<SupervisedChild*> learner = children_of("learner");
  const std::vector<SupervisedChild*> replay = children_of("replay");
  supervisor_.stop(workers, [this] { take_statuses(); });
  // The learner needs nothing more: it writes its final checkpoint while replay drains.
  supervisor_.signal(learner, SIGTERM);
  // Let replay store what the workers published last (bounded).
  const double drain_deadline = monotonic_seconds() + 3.0;
  while (monotonic_seconds() < drain_deadline) {
    take_statuses();
    if (board_.transitions_stored() >= board_.transitions_published()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Both at once: the learner's final checkpoint and replay's final snapshot overlap (the
  // learner's second SIGTERM is harmless).
  std::vector<SupervisedChild*> services = learner;
  services.insert(services.end(), replay.begin(), replay.end());
  supervisor_.stop(services, [this] { take_statuses(); });
  take_statuses();
  const StatusLine last = write_line(true);
  std::fclose(jsonl);
  LaunchOutcome outcome;
  outcome.episodes = last.episodes;
  outcome.env_steps = last.env_steps;
  outcome.worker_restarts = last.worker_restarts;
  if (given_up != nullptr) {
    const SupervisedChild& c = *given_up;
    std::fprintf(stderr,
                 "cimarl launch: error: %s failed %d times within %g s (--max-restarts %d, "
                 "--restart-window %g), last %s; run stopped, no evaluation. Last line of %s: "
                 "%s\n",
                 c.name.c_str(), c.failures.failures(), options_.restart_window_s,
                 options_.max_restarts, options_.restart_window_s, c.last_exit.c_str(),
                 supervisor_.log_path(c).c_str(), supervisor_.last_log_line(c).c_str());
    outcome.exit_code = kLaunchGivenUpExitCode;
  } else {
    outcome.exit_code = reached ? 0 : 130;
  }
  return outcome;
}

}  // namespace

LaunchOutcome run_launcher(const LaunchOptions& options, const config::ExperimentConfig& cfg,
                           const std::string& run_dir, const std::atomic<bool>& stop) {
  Launcher launcher(options, cfg, run_dir, stop);
  return launcher.run();
}

}  // namespace cimarl
