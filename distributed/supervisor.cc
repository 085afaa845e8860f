#include "distributed/supervisor.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <utility>

#include <spdlog/spdlog.h>

#include "common/process.h"

namespace cimarl {

std::optional<double> RestartRecord::fail(const RestartPolicy& policy, double now_s) {
  times_.push_back(now_s);
  while (now_s - times_.front() > policy.window_s) times_.pop_front();
  const int n = failures();
  if (n > policy.max_restarts) return std::nullopt;
  // 0.5 s, 1 s, 2 s, ... for the failures within the window: a child that cannot start does
  // not spin, one that died once in a long run comes back after the first delay.
  return std::min(policy.delay_max_s, policy.delay_s * std::pow(2.0, n - 1));
}

Supervisor::Supervisor(SupervisorOptions options, CommandLine command_line)
    : options_(std::move(options)), command_line_(std::move(command_line)) {}

SupervisedChild& Supervisor::add(std::string name, std::string role, uint32_t worker_id) {
  SupervisedChild& c = children_.emplace_back();
  c.name = std::move(name);
  c.role = std::move(role);
  c.worker_id = worker_id;
  return c;
}

std::string Supervisor::log_path(const SupervisedChild& c) const {
  return options_.log_dir + "/" + c.name + ".log";
}

void Supervisor::start_all(double now_s) {
  for (SupervisedChild& c : children_) spawn(c, now_s);
}

void Supervisor::spawn(SupervisedChild& c, double now_s) {
  c.pid = start_process(command_line_(c), {log_path(c)});
  c.running = true;
  c.heard_s = now_s;
  c.reported = c.busy = false;
  c.killed_for.clear();
  spdlog::info("launch: started {} (pid {}){}", c.name, c.pid,
               c.restarts > 0 ? " restart " + std::to_string(c.restarts) : "");
  changed();
}

void Supervisor::heard(pid_t pid, const std::string& role, bool busy, double now_s) {
  for (SupervisedChild& c : children_) {
    if (c.running && c.pid == pid && c.role == role) {
      c.heard_s = now_s;
      c.reported = true;
      c.busy = busy;
    }
  }
}

void Supervisor::ended(SupervisedChild& c, int wait_status, double now_s) {
  c.running = false;
  c.last_exit = describe_exit(wait_status);
  if (!c.killed_for.empty()) c.last_exit += " by launch: " + c.killed_for;
  if (stopping_ || given_up_ != nullptr) {
    spdlog::info("launch: {} (pid {}) ended ({})", c.name, c.pid, c.last_exit);
  } else if (const std::optional<double> delay = c.failures.fail(options_.restart, now_s)) {
    c.restart_at_s = now_s + *delay;
    spdlog::warn(
        "launch: {} (pid {}) died ({}); restarting in {:.1f} s (restart {} of at most {} "
        "within {} s)",
        c.name, c.pid, c.last_exit, *delay, c.failures.failures(), options_.restart.max_restarts,
        options_.restart.window_s);
  } else {
    given_up_ = &c;
    spdlog::error(
        "launch: {} (pid {}) died ({}): {} failures within {} s (--max-restarts {}); "
        "giving up",
        c.name, c.pid, c.last_exit, c.failures.failures(), options_.restart.window_s,
        options_.restart.max_restarts);
  }
  changed();
}

void Supervisor::reap(double now_s) {
  for (SupervisedChild& c : children_) {
    if (!c.running) continue;
    if (const std::optional<int> status = poll_exit(c.pid)) ended(c, *status, now_s);
  }
}

// A child that stopped reporting (stopped, deadlocked, stuck in a system call) is killed;
// reap() then restarts it like one that died.
void Supervisor::kill_hung(double now_s) {
  const WatchdogPolicy& w = options_.watchdog;
  if (w.hang_timeout_s <= 0 || stopping_ || given_up_ != nullptr) return;
  for (SupervisedChild& c : children_) {
    if (!c.running || !c.killed_for.empty()) continue;
    const bool lenient = c.busy || !c.reported;
    const double limit = lenient ? w.busy_timeout_s : w.hang_timeout_s;
    const double silent = now_s - c.heard_s;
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
    for (SupervisedChild& other : children_) {
      if (&other != &c && other.running) other.heard_s = std::max(other.heard_s, now_s);
    }
  }
}

void Supervisor::supervise(double now_s) {
  kill_hung(now_s);
  reap(now_s);
  if (given_up_ != nullptr || stopping_) return;
  for (SupervisedChild& c : children_) {
    if (c.running || c.restart_at_s < 0 || now_s < c.restart_at_s) continue;
    c.restart_at_s = -1;
    ++c.restarts;
    spawn(c, now_s);
  }
}

void Supervisor::signal(const std::vector<SupervisedChild*>& which, int sig) {
  stopping_ = true;
  for (SupervisedChild* c : which) {
    if (c->running) kill(c->pid, sig);
  }
}

void Supervisor::stop(const std::vector<SupervisedChild*>& which,
                      const std::function<void()>& while_waiting) {
  stopping_ = true;
  std::vector<SupervisedChild*> running;
  std::vector<pid_t> pids;
  for (SupervisedChild* c : which) {
    if (!c->running) continue;
    running.push_back(c);
    pids.push_back(c->pid);
  }
  const std::vector<StoppedProcess> stopped = stop_processes(pids, SIGTERM, options_.grace_s, [&] {
    if (while_waiting) while_waiting();
    return false;
  });
  for (size_t i = 0; i < running.size(); ++i) {
    SupervisedChild& c = *running[i];
    if (stopped[i].killed) {
      spdlog::warn("launch: {} (pid {}) did not stop within {} s; SIGKILL", c.name, c.pid,
                   options_.grace_s);
    }
    ended(c, stopped[i].wait_status, 0);
  }
  reap(0);  // no restarts: the time does not matter
}

std::string Supervisor::last_log_line(const SupervisedChild& c) const {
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

}  // namespace cimarl
