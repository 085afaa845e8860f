// The supervisor behind `cimarl launch` (cli/launch.cc parses and checks the flags): replay,
// learner and K workers as child processes of this binary; one progress line; the combined
// counters appended to <run>/status.jsonl every second; children that die restarted with a
// growing delay, or given up; all stopped in order (workers, learner, replay); the final
// checkpoint evaluated.
#include "distributed/launcher.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <utility>

#include <vector>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "common/dds/dds_log.h"
#include "common/dds/endpoint.h"
#include "common/dds/participant.h"
#include "common/files.h"
#include "distributed/service_context.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"
#include "learner/evaluate.h"
#include "sim/env.h"

namespace cimarl {
namespace {

struct Child {
  std::string name;  // "replay", "learner", "worker0" ...
  std::string role;
  uint32_t worker_id = 0;
  pid_t pid = -1;
  int restarts = 0;
  bool running = false;
  std::deque<double> failures;  // times of the deaths within the restart window
  double restart_at_s = -1;     // a restart is due then; -1: none pending
  std::string last_exit;        // how it ended last: "exit code 1", "killed by signal 9"
  // Watchdog: when its last Status came (or when it was started), whether it said busy, and
  // why launch killed it (empty: launch did not).
  double heard_s = 0;
  bool reported = false;
  bool busy = false;
  std::string killed_for;
};

struct StatusKey {
  std::string role;
  uint64_t instance_id;
  int64_t pid;
  bool operator<(const StatusKey& o) const {
    return std::tie(role, instance_id, pid) < std::tie(o.role, o.instance_id, o.pid);
  }
};

struct StatusCopy {
  cimarl_msg_Status msg{};              // strings and sequences cleared: only numbers are kept
  std::vector<double> episode_metrics;  // msg.episode_metrics, copied
  double received_s = 0;
};

class Launcher {
 public:
  Launcher(LaunchOptions options, config::ExperimentConfig cfg, std::string run_dir,
           const std::atomic<bool>& stop)
      : options_(std::move(options)),
        cfg_(std::move(cfg)),
        run_dir_(std::move(run_dir)),
        stop_(stop) {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0) throw std::runtime_error("cannot read /proc/self/exe");
    exe_ = std::string(buf, static_cast<size_t>(n));
  }

  int run();

 private:
  std::vector<std::string> child_argv(const Child& c) const;
  void spawn(Child& c);
  void reap(bool restart);
  void schedule_restart(Child& c);
  void start_due_restarts();
  void kill_hung_children();
  std::string log_path(const Child& c) const { return run_dir_ + "/logs/" + c.name + ".log"; }
  std::string last_log_line(const Child& c) const;
  void take_statuses();
  nlohmann::json combined() const;
  void write_children_file() const;
  void print_progress(const nlohmann::json& s, bool final_line);
  void stop_children(const std::vector<Child*>& which);
  bool all_exited(const std::vector<Child*>& which) const;

  LaunchOptions options_;
  config::ExperimentConfig cfg_;
  std::string run_dir_;
  const std::atomic<bool>& stop_;
  std::string exe_;
  std::string config_path_;
  std::vector<Child> children_;
  std::unique_ptr<ServiceContext> ctx_;
  sim::EnvSpec scenario_spec_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<cimarl_msg_Status>> status_reader_;
  std::map<StatusKey, StatusCopy> statuses_;
  dds::DropCounter drops_{"launcher"};
  bool stopping_ = false;
  const Child* given_up_ = nullptr;  // the child that failed too often: the run stops
  double start_s_ = 0;
  double last_progress_s_ = 0;
  uint64_t last_env_steps_ = 0;
  int64_t last_updates_ = 0;
};

// A number as a flag's value, without losing digits.
std::string flag_number(double x) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

std::vector<std::string> Launcher::child_argv(const Child& c) const {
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

void Launcher::spawn(Child& c) {
  const std::vector<std::string> argv = child_argv(c);
  const std::string log_path = this->log_path(c);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for " + c.name);
  if (pid == 0) {
    // Child: die with the launcher, own process group (Ctrl-C goes to the launcher, which
    // stops the children in order), output to the run's logs/.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(1);
    setpgid(0, 0);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    // Nothing of the launcher's reaches the role: its DDS sockets stay its own.
    close_range(3, ~0U, 0);
    std::vector<char*> cargv;
    cargv.reserve(argv.size() + 1);
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    execv(exe_.c_str(), cargv.data());
    _exit(127);
  }
  c.pid = pid;
  c.running = true;
  c.heard_s = monotonic_seconds();
  c.reported = c.busy = false;
  c.killed_for.clear();
  spdlog::info("launch: started {} (pid {}){}", c.name, pid,
               c.restarts > 0 ? " restart " + std::to_string(c.restarts) : "");
  write_children_file();
}

void Launcher::write_children_file() const {
  nlohmann::json j;
  j["launcher"] = getpid();
  nlohmann::json workers = nlohmann::json::array();
  for (const Child& c : children_) {
    if (c.role == "worker") {
      workers.push_back(c.running ? c.pid : -1);
    } else {
      j[c.role] = c.running ? c.pid : -1;
    }
  }
  j["workers"] = workers;
  write_file_atomic(run_dir_ + "/children.json", j.dump() + "\n");
}

void Launcher::reap(bool restart) {
  for (;;) {
    int wstatus = 0;
    const pid_t pid = waitpid(-1, &wstatus, WNOHANG);
    if (pid <= 0) return;
    for (Child& c : children_) {
      if (c.pid != pid || !c.running) continue;
      c.running = false;
      c.last_exit = WIFSIGNALED(wstatus) ? "killed by signal " + std::to_string(WTERMSIG(wstatus))
                                         : "exit code " + std::to_string(WEXITSTATUS(wstatus));
      if (!c.killed_for.empty()) c.last_exit += " by launch: " + c.killed_for;
      if (restart && !stopping_) {
        schedule_restart(c);
      } else {
        spdlog::info("launch: {} (pid {}) ended ({})", c.name, pid, c.last_exit);
      }
      write_children_file();
    }
  }
}

void Launcher::schedule_restart(Child& c) {
  const double now = monotonic_seconds();
  c.failures.push_back(now);
  while (now - c.failures.front() > options_.restart_window_s) c.failures.pop_front();
  const int failures = static_cast<int>(c.failures.size());
  if (failures > options_.max_restarts) {
    given_up_ = &c;
    spdlog::error(
        "launch: {} (pid {}) died ({}): {} failures within {} s (--max-restarts {}); "
        "giving up",
        c.name, c.pid, c.last_exit, failures, options_.restart_window_s, options_.max_restarts);
    return;
  }
  // 0.5 s, 1 s, 2 s, ... for the failures within the window: a child that cannot start does
  // not spin, one that died once in a long run comes back after the first delay.
  const double delay = std::min(options_.restart_delay_max_s,
                                options_.restart_delay_s * std::pow(2.0, failures - 1));
  c.restart_at_s = now + delay;
  spdlog::warn(
      "launch: {} (pid {}) died ({}); restarting in {:.1f} s (restart {} of at most {} "
      "within {} s)",
      c.name, c.pid, c.last_exit, delay, failures, options_.max_restarts,
      options_.restart_window_s);
}

// A child that stopped reporting (stopped, deadlocked, stuck in a system call) is killed;
// reap() then restarts it like one that died.
void Launcher::kill_hung_children() {
  if (options_.hang_timeout_s <= 0) return;
  const double now = monotonic_seconds();
  for (Child& c : children_) {
    if (!c.running || !c.killed_for.empty()) continue;
    const bool lenient = c.busy || !c.reported;
    const double limit = lenient ? options_.busy_timeout_s : options_.hang_timeout_s;
    const double silent = now - c.heard_s;
    if (silent <= limit) continue;
    char reason[192];
    std::snprintf(reason, sizeof(reason), "hung: no status for %.1f s (%s %g s)", silent,
                  !c.reported ? "none since its start, --busy-timeout"
                              : (c.busy ? "last said busy, --busy-timeout" : "--hang-timeout"),
                  limit);
    c.killed_for = reason;
    spdlog::warn("launch: {} (pid {}) {}; SIGKILL", c.name, c.pid, c.killed_for);
    kill(c.pid, SIGKILL);
    // The others may be silent because of this one (a reliable write waiting on a stopped
    // reader until its lease ends): each gets a whole bound again from now.
    for (Child& other : children_) {
      if (&other != &c && other.running) other.heard_s = std::max(other.heard_s, now);
    }
  }
}

void Launcher::start_due_restarts() {
  const double now = monotonic_seconds();
  for (Child& c : children_) {
    if (c.running || c.restart_at_s < 0 || now < c.restart_at_s) continue;
    c.restart_at_s = -1;
    ++c.restarts;
    spawn(c);
  }
}

// The last non-empty line of a child's log (its error message when it failed on start).
std::string Launcher::last_log_line(const Child& c) const {
  std::ifstream in(log_path(c), std::ios::binary | std::ios::ate);
  if (!in) return "(no log)";
  constexpr std::streamoff kTail = 8192;
  const std::streamoff size = in.tellg();
  in.seekg(std::max<std::streamoff>(0, size - kTail));
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last.empty() ? "(empty log)" : last;
}

void Launcher::take_statuses() {
  const double now = monotonic_seconds();
  status_reader_->take([&](const cimarl_msg_Status& m) {
    if (!accept_status(*ctx_, m, drops_)) return;
    for (Child& c : children_) {  // the watchdog's heartbeat
      if (c.running && c.pid == m.process_id && c.role == m.role) {
        c.heard_s = now;
        c.reported = true;
        c.busy = m.busy;
      }
    }
    // A busy status may be sent before a restore: its counters are not the role's.
    if (m.busy) return;
    const StatusKey key{m.role, m.instance_id, m.process_id};
    auto it = statuses_.find(key);
    if (it == statuses_.end()) {
      const size_t limit = static_cast<size_t>(cfg_.limits().max_status_sources());
      if (statuses_.size() >= limit) {  // refused, not evicted: sums over processes stay exact
        drops_.count(dds::DropReason::kOverLimit,
                     "topic cimarl/status, role " + key.role + " instance " +
                         std::to_string(key.instance_id) + " pid " + std::to_string(key.pid) +
                         ": " + std::to_string(statuses_.size()) +
                         " status sources known already (limits.max_status_sources)");
        return;
      }
      it = statuses_.emplace(key, StatusCopy{}).first;
    }
    StatusCopy& copy = it->second;
    copy.msg = m;
    copy.msg.run_id = copy.msg.experiment = copy.msg.role = nullptr;
    copy.episode_metrics.assign(m.episode_metrics._buffer,
                                m.episode_metrics._buffer + m.episode_metrics._length);
    copy.msg.episode_metrics = {};
    copy.received_s = now;
  });
}

nlohmann::json Launcher::combined() const {
  uint64_t env_steps = 0, episodes = 0, published = 0;
  double ret = 0;
  std::vector<double> metrics(ctx_->metric_names.size(), 0.0);
  int reporting = 0;
  const cimarl_msg_Status* replay = nullptr;
  const cimarl_msg_Status* learner = nullptr;
  double replay_t = -1, learner_t = -1;
  std::map<uint64_t, std::pair<double, const StatusCopy*>> latest_worker;
  for (const auto& [key, s] : statuses_) {
    const cimarl_msg_Status& m = s.msg;
    if (key.role == "worker") {
      env_steps += m.env_steps;
      episodes += m.episodes;
      published += m.transitions_published;
      auto& lw = latest_worker[key.instance_id];
      if (s.received_s > lw.first) lw = {s.received_s, &s};
    } else if (key.role == "replay" && s.received_s > replay_t) {
      replay = &m;
      replay_t = s.received_s;
    } else if (key.role == "learner" && s.received_s > learner_t) {
      learner = &m;
      learner_t = s.received_s;
    }
  }
  for (const auto& [id, lw] : latest_worker) {
    if (lw.second->msg.episodes == 0) continue;
    ret += lw.second->msg.episode_return;
    const std::vector<double>& reported = lw.second->episode_metrics;
    for (size_t k = 0; k < reported.size() && k < metrics.size(); ++k) metrics[k] += reported[k];
    ++reporting;
  }
  int worker_restarts = 0, replay_restarts = 0, learner_restarts = 0;
  nlohmann::json pids, worker_pids = nlohmann::json::array();
  for (const Child& c : children_) {
    if (c.role == "worker") {
      worker_restarts += c.restarts;
      worker_pids.push_back(c.running ? c.pid : -1);
    } else {
      (c.role == "replay" ? replay_restarts : learner_restarts) = c.restarts;
      pids[c.role] = c.running ? c.pid : -1;
    }
  }
  pids["workers"] = worker_pids;
  nlohmann::json j;
  j["time_s"] = monotonic_seconds() - start_s_;
  j["env_steps"] = env_steps;
  j["episodes"] = episodes;
  j["transitions_published"] = published;
  j["transitions_stored"] = replay ? replay->transitions_stored : 0;
  j["transition_gaps"] = replay ? replay->transition_gaps : 0;
  j["replay_size"] = replay ? replay->replay_size : 0;
  j["samples_served"] = replay ? replay->samples_served : 0;
  j["updates"] = learner ? learner->updates : 0;
  j["policy_version"] = learner ? learner->policy_version : 0;
  j["policy_lag"] = {{"p50", learner ? learner->policy_lag_p50 : 0},
                     {"p90", learner ? learner->policy_lag_p90 : 0},
                     {"max", learner ? learner->policy_lag_max : 0}};
  j["learner_wait_fraction"] = learner ? learner->wait_fraction : 0.0;
  // Learner steps that met non-finite values (a restarted learner counts from 0 again).
  j["nonfinite"] = {{"losses", learner ? learner->nonfinite_losses : 0},
                    {"gradients", learner ? learner->nonfinite_gradients : 0},
                    {"weights", learner ? learner->nonfinite_weights : 0}};
  j["episode_return"] = reporting > 0 ? ret / reporting : 0.0;
  // One key per metric of the scenario: episode_coverage, episode_distance, ...
  for (size_t k = 0; k < metrics.size(); ++k) {
    j["episode_" + ctx_->metric_names[k]] = reporting > 0 ? metrics[k] / reporting : 0.0;
  }
  j["worker_restarts"] = worker_restarts;
  j["replay_restarts"] = replay_restarts;
  j["learner_restarts"] = learner_restarts;
  // Over all roles' statuses and launch's own refusals, one key per reason.
  nlohmann::json dropped = nlohmann::json::object();
  for (const StatusDropField& f : kStatusDropFields) {
    uint64_t n = drops_.count_of(f.reason);
    for (const auto& [key, s] : statuses_) n += s.msg.*f.count;
    dropped[dds::drop_reason_name(f.reason)] = n;
  }
  j["dropped"] = dropped;
  // DDS Security's refusals, over every process of the run and launch itself (--secure).
  const dds::DdsLogCounts own = dds::dds_log_counts();
  uint64_t handshakes = own.handshakes_refused, permissions = own.permissions_refused;
  for (const auto& [key, s] : statuses_) {
    handshakes += s.msg.security_handshakes_refused;
    permissions += s.msg.security_permissions_refused;
  }
  j["security_refused"] = {{"handshakes", handshakes}, {"permissions", permissions}};
  j["pids"] = pids;
  // How old the replay and learner counters above are (-1: none yet): a killed role's last
  // counters stand until its successor reports.
  const double now = monotonic_seconds();
  j["status_age_s"] = {{"replay", replay ? now - replay_t : -1.0},
                       {"learner", learner ? now - learner_t : -1.0}};
  return j;
}

void Launcher::print_progress(const nlohmann::json& s, bool final_line) {
  if (options_.no_progress && !final_line) return;
  const double now = monotonic_seconds();
  const double dt = std::max(1e-9, now - last_progress_s_);
  const uint64_t steps = s["env_steps"].get<uint64_t>();
  const int64_t updates = s["updates"].get<int64_t>();
  const double sps = (steps >= last_env_steps_ ? steps - last_env_steps_ : 0) / dt;
  const double ups = (updates >= last_updates_ ? updates - last_updates_ : 0) / dt;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const int shown_index = sim::metric_index(scenario_spec_, cfg_.train().progress_metric(),
                                            "train.progress_metric", "launch");
  const std::string shown = shown_index >= 0 ? scenario_spec_.metric_names[shown_index] : "";
  std::fprintf(stderr,
               "%s[launch] ep %llu/%lld | %.0f steps/s | %.1f upd/s | lag p50 %llu p90 %llu | "
               "replay %llu | return %.2f | %s %.2f | restarts %d/%d/%d%s",
               tty ? "\r" : "", static_cast<unsigned long long>(s["episodes"].get<uint64_t>()),
               static_cast<long long>(cfg_.train().episodes()), sps, ups,
               static_cast<unsigned long long>(s["policy_lag"]["p50"].get<uint64_t>()),
               static_cast<unsigned long long>(s["policy_lag"]["p90"].get<uint64_t>()),
               static_cast<unsigned long long>(s["replay_size"].get<uint64_t>()),
               s["episode_return"].get<double>(), shown.empty() ? "-" : shown.c_str(),
               shown.empty() ? 0.0 : s["episode_" + shown].get<double>(),
               s["worker_restarts"].get<int>(), s["replay_restarts"].get<int>(),
               s["learner_restarts"].get<int>(), (final_line || !tty) ? "\n" : "   ");
  std::fflush(stderr);
  last_progress_s_ = now;
  last_env_steps_ = steps;
  last_updates_ = updates;
}

bool Launcher::all_exited(const std::vector<Child*>& which) const {
  for (const Child* c : which) {
    if (c->running) return false;
  }
  return true;
}

void Launcher::stop_children(const std::vector<Child*>& which) {
  for (Child* c : which) {
    if (c->running) kill(c->pid, SIGTERM);
  }
  const double deadline = monotonic_seconds() + options_.grace_s;
  while (!all_exited(which) && monotonic_seconds() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    take_statuses();
    reap(false);
  }
  for (Child* c : which) {
    if (!c->running) continue;
    spdlog::warn("launch: {} (pid {}) did not stop within {} s; SIGKILL", c->name, c->pid,
                 options_.grace_s);
    kill(c->pid, SIGKILL);
    waitpid(c->pid, nullptr, 0);
    c->running = false;
  }
  write_children_file();
}

int Launcher::run() {
  make_dirs(run_dir_ + "/logs");
  config_path_ = run_dir_ + "/config.pbtxt";
  write_file_atomic(config_path_, to_text(cfg_));
  ctx_ = std::make_unique<ServiceContext>(make_service_context(cfg_));
  scenario_spec_ = sim::scenario_spec(cfg_);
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
               ctx_->identity.run_id, run_dir_, po.domain_id,
               participant_->domain().config().source, options_.workers, cfg_.train().episodes());

  children_.push_back({"replay", "replay"});
  children_.push_back({"learner", "learner"});
  for (int k = 0; k < options_.workers; ++k) {
    Child w{"worker" + std::to_string(k), "worker"};
    w.worker_id = static_cast<uint32_t>(k);
    children_.push_back(w);
  }
  start_s_ = last_progress_s_ = monotonic_seconds();
  for (Child& c : children_) spawn(c);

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
    nlohmann::json s = combined();
    if (std::fprintf(jsonl, "%s\n", s.dump().c_str()) < 0 || std::fflush(jsonl) != 0) {
      throw std::runtime_error(jsonl_path + ": write failed: " + std::strerror(errno));
    }
    print_progress(s, final_line);
    return s;
  };
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    take_statuses();
    kill_hung_children();
    reap(true);
    if (given_up_ != nullptr) break;
    start_due_restarts();
    if (monotonic_seconds() >= next_line) {
      write_line(false);
      next_line += 1.0;
    }
    if (combined()["episodes"].get<int64_t>() >= cfg_.train().episodes()) {
      reached = true;
      break;
    }
  }
  stopping_ = true;
  std::fprintf(stderr, "\n");
  spdlog::info("launch: {}; stopping workers, then learner and replay together",
               reached ? "episodes reached"
                       : (given_up_ != nullptr ? given_up_->name + " given up" : "stop requested"));
  std::vector<Child*> workers, learner, replay;
  for (Child& c : children_) {
    (c.role == "worker" ? workers : (c.role == "learner" ? learner : replay)).push_back(&c);
  }
  stop_children(workers);
  // The learner needs nothing more: it writes its final checkpoint while replay drains.
  for (Child* c : learner) {
    if (c->running) kill(c->pid, SIGTERM);
  }
  // Let replay store what the workers published last (bounded).
  const double drain_deadline = monotonic_seconds() + 3.0;
  while (monotonic_seconds() < drain_deadline) {
    take_statuses();
    const nlohmann::json s = combined();
    if (s["transitions_stored"].get<uint64_t>() >= s["transitions_published"].get<uint64_t>()) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Both at once: the learner's final checkpoint and replay's final snapshot overlap.
  std::vector<Child*> services = learner;
  services.insert(services.end(), replay.begin(), replay.end());
  stop_children(services);  // the learner gets a second SIGTERM: harmless
  take_statuses();
  const nlohmann::json last = write_line(true);
  std::fclose(jsonl);
  if (given_up_ != nullptr) {
    const Child& c = *given_up_;
    std::fprintf(stderr,
                 "cimarl launch: error: %s failed %zu times within %g s (--max-restarts %d, "
                 "--restart-window %g), last %s; run stopped, no evaluation. Last line of %s: "
                 "%s\n",
                 c.name.c_str(), c.failures.size(), options_.restart_window_s,
                 options_.max_restarts, options_.restart_window_s, c.last_exit.c_str(),
                 log_path(c).c_str(), last_log_line(c).c_str());
    return kLaunchGivenUpExitCode;
  }

  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(run_dir_, &used);
  auto algorithm = make_algorithm(cfg_, ctx_->layout);
  algorithm->load(ckpt.learner());
  const EvalResult r = evaluate(cfg_, algorithm->policy().block(), options_.eval_episodes,
                                static_cast<uint64_t>(options_.eval_seed));
  std::printf(
      "run %s: %llu episodes, %llu env steps, %lld updates, %d worker restarts; "
      "checkpoint %s\n",
      run_dir_.c_str(), static_cast<unsigned long long>(last["episodes"].get<uint64_t>()),
      static_cast<unsigned long long>(last["env_steps"].get<uint64_t>()),
      static_cast<long long>(algorithm->updates()), last["worker_restarts"].get<int>(),
      used.c_str());
  std::printf("eval over %d episodes (seed %lld, no exploration): %s\n", r.episodes,
              static_cast<long long>(options_.eval_seed), describe_metrics(r).c_str());
  std::printf("%s\n", to_json(r).c_str());
  std::fflush(stdout);
  return reached ? 0 : 130;
}

}  // namespace

int run_launcher(const LaunchOptions& options, const config::ExperimentConfig& cfg,
                 const std::string& run_dir, const std::atomic<bool>& stop) {
  Launcher launcher(options, cfg, run_dir, stop);
  return launcher.run();
}

}  // namespace cimarl
