// The supervision of `cimarl launch`'s children (distributed/launcher.cc): each started
// through common/process.h with its output in <log_dir>/<name>.log, restarted after a delay
// that grows with its failures within a window, given up after too many, killed when its
// heartbeat (its Status) stops coming, and stopped in a bound (SIGTERM, then SIGKILL).
// Knows processes and times only: what a child is for, and its Status, are the caller's.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cimarl {

// A child that dies is started again after delay_s, doubling with each failure within
// window_s up to delay_max_s; more than max_restarts failures within the window give up on it.
struct RestartPolicy {
  int max_restarts = 5;
  double window_s = 60;
  double delay_s = 0.5;
  double delay_max_s = 10;
};

// A child's failures within the restart window, and what one more means.
class RestartRecord {
 public:
  // Records a failure at `now_s`: the delay before the child starts again, or nullopt when
  // it has failed more than policy.max_restarts times within policy.window_s (give up).
  std::optional<double> fail(const RestartPolicy& policy, double now_s);
  // Failures within the window as of the last fail().
  int failures() const { return static_cast<int>(times_.size()); }

 private:
  std::deque<double> times_;
};

// A child whose last heartbeat is older than hang_timeout_s (busy_timeout_s while it said it
// is busy, and before its first heartbeat) is killed (SIGKILL) and restarted like one that
// died. hang_timeout_s 0: no watchdog.
struct WatchdogPolicy {
  double hang_timeout_s = 10;
  double busy_timeout_s = 120;
};

struct SupervisorOptions {
  RestartPolicy restart;
  WatchdogPolicy watchdog;
  double grace_s = 10;  // SIGTERM -> SIGKILL in stop()
  std::string log_dir;  // each child's output: <log_dir>/<name>.log (appended to)
};

struct SupervisedChild {
  std::string name;  // "replay", "learner", "worker0" ...
  std::string role;
  uint32_t worker_id = 0;
  pid_t pid = -1;
  bool running = false;
  int restarts = 0;  // starts after the first
  RestartRecord failures;
  double restart_at_s = -1;  // a restart is due then; -1: none pending
  std::string last_exit;     // how it ended last: "exit code 1", "killed by signal 9"
  // Watchdog: when its last heartbeat came (or when it was started), whether that said busy,
  // and why the supervisor killed it (empty: it did not).
  double heard_s = 0;
  bool reported = false;
  bool busy = false;
  std::string killed_for;
};

class Supervisor {
 public:
  // The argv of a child's next start (its restarts so far in child.restarts).
  using CommandLine = std::function<std::vector<std::string>(const SupervisedChild&)>;

  Supervisor(SupervisorOptions options, CommandLine command_line);

  // Adds a child (not started). References stay valid while the supervisor lives.
  SupervisedChild& add(std::string name, std::string role, uint32_t worker_id = 0);
  // Called after a child started or ended (launch rewrites children.json).
  void on_change(std::function<void()> f) { on_change_ = std::move(f); }

  void start_all(double now_s);
  // A heartbeat from process `pid` of `role` (launch: an accepted Status).
  void heard(pid_t pid, const std::string& role, bool busy, double now_s);
  // One round at `now_s`: kills hung children, reaps those that ended (each to start again
  // after its delay, or given up), starts the restarts that are due. Nothing restarts once
  // given_up() or after stop()/signal(), and the watchdog then rests.
  void supervise(double now_s);
  // The child that failed too often (the run stops), or null.
  const SupervisedChild* given_up() const { return given_up_; }

  // Sends `sig` to the running children of `which`; no restarts from now on.
  void signal(const std::vector<SupervisedChild*>& which, int sig);
  // Stops the running children of `which`: SIGTERM, SIGKILL to those still there after
  // grace_s, all reaped; `while_waiting` is called about every 20 ms meanwhile. Children not
  // in `which` that ended meanwhile are reaped too. No restarts from now on.
  void stop(const std::vector<SupervisedChild*>& which,
            const std::function<void()>& while_waiting = {});
  bool stopping() const { return stopping_; }

  std::deque<SupervisedChild>& children() { return children_; }
  const std::deque<SupervisedChild>& children() const { return children_; }
  std::string log_path(const SupervisedChild& c) const;
  // The last non-empty line of a child's log (its error message when it failed on start).
  std::string last_log_line(const SupervisedChild& c) const;

 private:
  void spawn(SupervisedChild& c, double now_s);
  void ended(SupervisedChild& c, int wait_status, double now_s);
  void kill_hung(double now_s);
  void reap(double now_s);
  void changed() const {
    if (on_change_) on_change_();
  }

  SupervisorOptions options_;
  CommandLine command_line_;
  std::function<void()> on_change_;
  std::deque<SupervisedChild> children_;
  const SupervisedChild* given_up_ = nullptr;
  bool stopping_ = false;
};

}  // namespace cimarl
