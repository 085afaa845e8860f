#include "cli/experiment/runner.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "cli/experiment/run_files.h"
#include "common/files.h"
#include "common/process.h"

namespace cimarl::experiment {
namespace {

std::atomic<int> g_signals{0};
void on_signal(int /*sig*/) { g_signals.fetch_add(1); }

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string tail_lines(const std::string& path, int n) {
  std::ifstream in(path);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > n) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += "    " + l + "\n";
  return out;
}

enum class Stage { kTrain, kEval };

struct Active {
  const RunSpec* run = nullptr;
  Stage stage = Stage::kTrain;
  int eval = -1;  // kEval: -1 the plan's evaluation, k the run's extra_evals[k]
  pid_t pid = -1;
  Clock::time_point started;
  int64_t episodes_at_start = 0;  // of this training segment
};

// The extra evaluation's label ("" for the plan's evaluation).
std::string eval_label(const Active& a) {
  return a.eval < 0 ? "" : a.run->extra_evals.at(static_cast<size_t>(a.eval)).label;
}

// Where an evaluation's stdout goes until its last line is kept as the JSON.
std::string eval_out_path(const Active& a) {
  const std::string label = eval_label(a);
  return a.run->dir + (label.empty() ? ".eval.out" : ".eval." + label + ".out");
}

// Seconds per training episode measured in this invocation, by (scenario, label).
class RateBook {
 public:
  void add(const RunSpec& r, int64_t episodes, double seconds) {
    if (episodes <= 0 || seconds <= 0) return;
    auto& m = by_key_[key(r)];
    m.first += static_cast<double>(episodes);
    m.second += seconds;
    all_.first += static_cast<double>(episodes);
    all_.second += seconds;
  }
  // -1 when nothing has been measured yet.
  double seconds_per_episode(const RunSpec& r) const {
    const auto it = by_key_.find(key(r));
    if (it != by_key_.end() && it->second.first > 0) return it->second.second / it->second.first;
    return all_.first > 0 ? all_.second / all_.first : -1;
  }
  void add_eval(double seconds) {
    eval_s_ += seconds;
    ++evals_;
  }
  double eval_seconds() const { return evals_ > 0 ? eval_s_ / evals_ : 0; }

 private:
  static std::string key(const RunSpec& r) { return r.scenario + "/" + r.label; }
  std::map<std::string, std::pair<double, double>> by_key_;  // episodes, seconds
  std::pair<double, double> all_{0, 0};
  double eval_s_ = 0;
  int evals_ = 0;
};

class PlanRunner {
 public:
  PlanRunner(const LoadedPlan& lp, double grace_s) : lp_(lp), grace_s_(grace_s), exe_(self_exe()) {}
  RunnerReport run();

 private:
  void start(const RunSpec& run);
  void start_stage(const RunSpec& run, Stage stage);
  void finished(Active a, int wait_status);
  void fail(const Active& a, const std::string& why);
  void print_progress(bool force);
  void stop_children(int signals_handled);

  const LoadedPlan& lp_;
  double grace_s_;
  std::string exe_;
  std::deque<const RunSpec*> queue_;
  std::vector<Active> active_;
  RateBook rates_;
  RunnerReport report_;
  int done_before_ = 0;
  int total_ = 0;
  bool stopping_ = false;
  Clock::time_point last_progress_{};
  bool tty_ = isatty(STDERR_FILENO) != 0;
};

void PlanRunner::start(const RunSpec& run) {
  make_dirs(std::filesystem::path(run.dir).parent_path().string());
  switch (run_status(run)) {
    case RunStatus::kEvaluate:
      start_stage(run, Stage::kEval);
      return;
    case RunStatus::kNew: {
      std::error_code ec;
      if (std::filesystem::exists(run.dir, ec)) {
        // A run that died before its first checkpoint: nothing to resume, start again.
        std::filesystem::remove_all(run.dir, ec);
      }
      start_stage(run, Stage::kTrain);
      return;
    }
    default:
      start_stage(run, Stage::kTrain);
  }
}

void PlanRunner::start_stage(const RunSpec& run, Stage stage) {
  std::vector<std::string> args;
  int eval = -1;
  if (stage == Stage::kEval) {
    const std::vector<int> missing = missing_evals(run);
    eval = missing.empty() ? -1 : missing.front();
    args = eval_args(run, lp_.plan, eval);
  } else {
    args = run_status(run) == RunStatus::kResume ? resume_args(run) : train_args(run);
  }
  {
    std::ofstream log(run.log_path(), std::ios::app);
    log << "### cimarl experiment: " << shell_join(args) << "\n";
  }
  Active a;
  a.run = &run;
  a.stage = stage;
  a.eval = eval;
  a.started = Clock::now();
  a.episodes_at_start = stage == Stage::kTrain ? last_logged_episode(run.dir) : 0;
  std::vector<std::string> argv = {exe_};
  argv.insert(argv.end(), args.begin(), args.end());
  // Evaluation's stdout is kept apart: its last line is the result.
  a.pid = stage == Stage::kEval ? start_process(argv, {eval_out_path(a), true, run.log_path()})
                                : start_process(argv, {run.log_path()});
  const std::string what = stage == Stage::kEval   ? (eval < 0 ? "eval" : "eval " + eval_label(a))
                           : args[1] == "--resume" ? "resume training"
                                                   : "train";
  std::fprintf(stderr, "%s[experiment] start %s: %s\n", tty_ ? "\r\033[K" : "", run.name().c_str(),
               what.c_str());
  active_.push_back(a);
}

void PlanRunner::fail(const Active& a, const std::string& why) {
  ++report_.failed;
  std::fprintf(stderr, "%s[experiment] FAILED %s: %s; log %s, last lines:\n%s",
               tty_ ? "\r\033[K" : "", a.run->name().c_str(), why.c_str(),
               a.run->log_path().c_str(), tail_lines(a.run->log_path(), 15).c_str());
}

void PlanRunner::finished(Active a, int wait_status) {
  const RunSpec& run = *a.run;
  const double seconds = seconds_between(a.started, Clock::now());
  const int code = exit_status(wait_status);
  if (a.stage == Stage::kTrain) {
    add_wall(run, seconds, 0);
    rates_.add(run, last_logged_episode(run.dir) - a.episodes_at_start, seconds);
    if (stopping_) return;
    if (code != 0) {
      fail(a, "train exited with status " + std::to_string(code));
      return;
    }
    if (run_status(run) != RunStatus::kEvaluate) {
      fail(a, "train exited 0 but left no checkpoint at episode " + std::to_string(run.episodes));
      return;
    }
    start_stage(run, Stage::kEval);
    return;
  }
  add_wall(run, 0, seconds);
  const std::string out_path = eval_out_path(a);
  std::string out;
  try {
    out = read_file(out_path);
  } catch (const std::exception&) {
  }
  {
    std::ofstream log(run.log_path(), std::ios::app);
    log << out;
  }
  std::error_code ec;
  std::filesystem::remove(out_path, ec);
  if (stopping_) return;
  if (code != 0) {
    fail(a, (a.eval < 0 ? "eval" : "eval " + eval_label(a)) + " exited with status " +
                std::to_string(code));
    return;
  }
  while (!out.empty() && out.back() == '\n') out.pop_back();
  const std::string last =
      out.substr(out.find_last_of('\n') == std::string::npos ? 0 : out.find_last_of('\n') + 1);
  try {
    const EvalResult r = parse_eval_json(last, run.name() + " eval output");
    write_file_atomic(run.eval_path(eval_label(a)), last + "\n");
    rates_.add_eval(seconds);
    if (!missing_evals(run).empty()) {
      std::fprintf(stderr, "%s[experiment] %s %s: %s\n", tty_ ? "\r\033[K" : "", run.name().c_str(),
                   a.eval < 0 ? "eval" : ("eval " + eval_label(a)).c_str(),
                   describe_eval(r).c_str());
      start_stage(run, Stage::kEval);
      return;
    }
    ++report_.finished;
    std::fprintf(stderr, "%s[experiment] done %s: %s (%s)\n", tty_ ? "\r\033[K" : "",
                 run.name().c_str(), describe_eval(r).c_str(),
                 duration_text(read_wall(run).train_s + read_wall(run).eval_s).c_str());
  } catch (const std::exception& e) {
    fail(a, e.what());
  }
}

void PlanRunner::print_progress(bool force) {
  const auto now = Clock::now();
  const double interval = tty_ ? 1.0 : 60.0;
  if (!force && seconds_between(last_progress_, now) < interval) return;
  last_progress_ = now;
  const int done = done_before_ + report_.finished;
  std::string line = "[experiment] " + std::to_string(done) + " done, " +
                     std::to_string(active_.size()) + " running, " + std::to_string(queue_.size()) +
                     " left";
  if (report_.failed > 0) line += ", " + std::to_string(report_.failed) + " failed";
  // Time left: remaining training episodes at the measured seconds per episode of their
  // entry (or of all), plus evaluations, shared by the slots.
  // Training segments under way count as measurements too.
  RateBook rates = rates_;
  for (const auto& a : active_) {
    if (a.stage != Stage::kTrain) continue;
    rates.add(*a.run, last_logged_episode(a.run->dir) - a.episodes_at_start,
              seconds_between(a.started, now));
  }
  double work_s = 0;
  bool known = true;
  auto add_work = [&](const RunSpec& r, int64_t at_episode) {
    const double spe = rates.seconds_per_episode(r);
    if (spe < 0) {
      known = false;
      return;
    }
    work_s += static_cast<double>(std::max<int64_t>(0, r.episodes - at_episode)) * spe +
              rates.eval_seconds();
  };
  for (const auto& a : active_) {
    const int64_t ep = last_logged_episode(a.run->dir);
    const double elapsed = seconds_between(a.started, now);
    if (a.stage == Stage::kTrain) {
      add_work(*a.run, ep);
      line +=
          " | " + a.run->name() + " " + std::to_string(ep) + "/" + std::to_string(a.run->episodes);
    } else {
      work_s += std::max(0.0, rates.eval_seconds() - elapsed);
      line += " | " + a.run->name() + " eval";
    }
  }
  for (const RunSpec* r : queue_) add_work(*r, last_logged_episode(r->dir));
  const double slots = static_cast<double>(std::max<size_t>(
      1, std::min<size_t>(static_cast<size_t>(lp_.jobs), active_.size() + queue_.size())));
  line += known ? " | about " + duration_text(work_s / slots) + " left" : " | time left: measuring";
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

// SIGINT to every child (training saves a checkpoint), SIGKILL to those still running after
// the grace period or at another signal; each then finished as usual.
void PlanRunner::stop_children(int signals_handled) {
  std::vector<pid_t> pids;
  for (const auto& a : active_) pids.push_back(a.pid);
  bool cut_short = false;
  const std::vector<StoppedProcess> stopped = stop_processes(pids, SIGINT, grace_s_, [&] {
    cut_short = g_signals.load() > signals_handled;
    return cut_short;
  });
  size_t killed = 0;
  for (const StoppedProcess& p : stopped) killed += p.killed ? 1 : 0;
  if (killed > 0) {
    std::fprintf(stderr, "[experiment] killing %zu children (%s)\n", killed,
                 cut_short ? "signalled again" : "still running after --grace");
  }
  const std::vector<Active> active = active_;
  active_.clear();
  for (size_t i = 0; i < stopped.size(); ++i) finished(active[i], stopped[i].wait_status);
}

RunnerReport PlanRunner::run() {
  total_ = static_cast<int>(lp_.runs.size());
  int resume = 0, evaluate = 0, fresh = 0;
  for (const auto& r : lp_.runs) {
    const RunStatus s = run_status(r);
    if (s == RunStatus::kDone) {
      ++done_before_;
      const int64_t trained = latest_checkpoint_episodes(r.dir);
      if (trained >= 0 && trained != r.episodes) {
        std::fprintf(stderr,
                     "[experiment] note: %s is done with %lld training episodes, the plan now "
                     "says %lld; kept (remove %s* to redo it)\n",
                     r.name().c_str(), static_cast<long long>(trained),
                     static_cast<long long>(r.episodes), r.dir.c_str());
      }
      continue;
    }
    queue_.push_back(&r);
    resume += s == RunStatus::kResume;
    evaluate += s == RunStatus::kEvaluate;
    fresh += s == RunStatus::kNew;
  }
  std::fprintf(stderr,
               "[experiment] %s: %d runs, %d already done; %zu runs to do (%d new, %d to resume, "
               "%d to evaluate), %d at a time, into %s\n",
               lp_.plan.name().c_str(), total_, done_before_, queue_.size(), fresh, resume,
               evaluate, lp_.jobs, lp_.out.c_str());
  if (queue_.empty()) return report_;

  g_signals = 0;
  auto old_int = std::signal(SIGINT, on_signal);
  auto old_term = std::signal(SIGTERM, on_signal);
  int signals_handled = 0;
  while (!active_.empty() || (!queue_.empty() && !stopping_)) {
    while (!stopping_ && !queue_.empty() && static_cast<int>(active_.size()) < lp_.jobs) {
      const RunSpec* r = queue_.front();
      queue_.pop_front();
      try {
        start(*r);
      } catch (const std::exception& e) {
        ++report_.failed;
        std::fprintf(stderr, "[experiment] FAILED %s: %s\n", r->name().c_str(), e.what());
      }
    }
    const int signals = g_signals.load();
    if (signals > signals_handled && !stopping_) {
      stopping_ = true;
      report_.interrupted = true;
      std::fprintf(stderr,
                   "%s[experiment] stopping: SIGINT to %zu running children (training saves a "
                   "checkpoint; killed after --grace %g s, or again to kill them)\n",
                   tty_ ? "\r\033[K" : "", active_.size(), grace_s_);
      stop_children(signals);
      signals_handled = signals;
      continue;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (size_t i = 0; i < active_.size(); ++i) {
        if (active_[i].pid != pid) continue;
        const Active a = active_[i];
        active_.erase(active_.begin() + static_cast<std::ptrdiff_t>(i));
        finished(a, status);
        break;
      }
      continue;
    }
    print_progress(false);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (tty_) std::fprintf(stderr, "\r\033[K");
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  std::fprintf(
      stderr, "[experiment] %d of %d runs done%s%s\n", done_before_ + report_.finished, total_,
      report_.failed > 0 ? (", " + std::to_string(report_.failed) + " failed").c_str() : "",
      report_.interrupted ? "; interrupted: run the same command again to resume" : "");
  return report_;
}

}  // namespace

RunnerReport run_plan(const LoadedPlan& lp, double grace_s) {
  return PlanRunner(lp, grace_s).run();
}

void print_dry_run(const LoadedPlan& lp) {
  const std::string exe = self_exe();
  int todo = 0;
  for (const auto& r : lp.runs) {
    const RunStatus s = run_status(r);
    std::printf("%s [%s]\n", r.name().c_str(), to_string(s));
    if (s == RunStatus::kDone) continue;
    ++todo;
    if (s != RunStatus::kEvaluate) {
      std::printf("  %s %s > %s 2>&1\n", exe.c_str(),
                  shell_join(s == RunStatus::kResume ? resume_args(r) : train_args(r)).c_str(),
                  r.log_path().c_str());
    }
    for (int k : missing_evals(r)) {
      const std::string label = k < 0 ? "" : r.extra_evals[static_cast<size_t>(k)].label;
      std::printf("  %s %s | tail -n 1 > %s\n", exe.c_str(),
                  shell_join(eval_args(r, lp.plan, k)).c_str(), r.eval_path(label).c_str());
    }
  }
  std::printf("%zu runs, %d to do, %d at a time; results to %s\n", lp.runs.size(), todo, lp.jobs,
              lp.results.c_str());
}

}  // namespace cimarl::experiment
