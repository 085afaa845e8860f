// soak_check: judges a `bench/soak.sh` run from what it left on disk, against what
// docs/spec/system.md ("Faults that training survives") promises.
//
// Inputs (written by bench/soak.sh):
//   RUN/status.jsonl      launch's counters, one line a second (docs/distributed.md)
//   RUN/config.pbtxt      the run's config (transitions_per_message, periods)
//   SOAK/events.jsonl     one line per kill: {"role", "pid", "line", "snapshot"?, "checkpoint"?,
//                         "resume"?}; "line" = status lines written before the kill
//   SOAK/memory.csv       time_s,role,pid,rss_kb samples
//
// Checks, each a named failure when it does not hold:
//   gaps        transition_gaps rises only within `--window` s after a replay kill
//   replay      the snapshot a killed replay left is no older than its period (+3 s); the
//               restarted replay never stores less than it; the batches it finds missing,
//               at >= transitions_per_message rows each, are no more than what was published
//               after the snapshot (the loss the spec allows: what arrived after it, and what
//               was sent while no replay ran)
//   learner     the restarted learner resumed from the newest checkpoint at the kill with its
//               update count and weight version, that checkpoint is no older than its
//               period (+3 s), and no later status shows fewer updates
//   progress    after every kill, updates and env steps rise again within `--window` s
//   memory      per role, after the warm-up, the largest RSS of the second half is within
//               10 % + 16 MB of the first half's
// Exit code 0 when all hold, 1 otherwise, 2 on unreadable input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/config.h"
#include "common/files.h"
#include "learner/checkpoint.h"
#include "replay/service_snapshot.h"

namespace cimarl {
namespace {

using nlohmann::json;

std::vector<json> read_json_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<json> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) {
      // A line cut by a kill of the writer is tolerated only at the end.
      if (in.peek() == EOF) break;
      throw std::runtime_error(path + ":" + std::to_string(n) + ": not JSON: " + line);
    }
    out.push_back(std::move(j));
  }
  return out;
}

int64_t num(const json& s, const char* key) { return s.value(key, int64_t{0}); }
double t_of(const json& s) { return s.value("time_s", 0.0); }

struct Checker {
  std::vector<json> status;
  std::vector<json> events;
  double window_s = 90;
  int64_t tpm = 1;
  double snapshot_period_s = 0, checkpoint_period_s = 0;
  std::vector<std::string> failures;
  std::ostringstream table;

  void fail(const std::string& what) { failures.push_back(what); }

  // Index of the first status line at or after `from` with time_s >= t.
  size_t line_at(double t, size_t from = 0) const {
    size_t i = from;
    while (i < status.size() && t_of(status[i]) < t) ++i;
    return i;
  }
  double kill_time(const json& e) const {
    const size_t l = e["line"].get<size_t>();
    return l == 0 ? 0 : t_of(status[std::min(l, status.size()) - 1]);
  }

  void check_gaps() {
    std::vector<double> replay_kills;
    for (const json& e : events) {
      if (e["role"] == "replay") replay_kills.push_back(kill_time(e));
    }
    for (size_t i = 1; i < status.size(); ++i) {
      if (num(status[i], "transition_gaps") <= num(status[i - 1], "transition_gaps")) continue;
      const double t = t_of(status[i]);
      const bool explained = std::any_of(replay_kills.begin(), replay_kills.end(),
                                         [&](double k) { return t >= k && t <= k + window_s; });
      if (!explained) {
        fail("gaps: transition_gaps rose from " +
             std::to_string(num(status[i - 1], "transition_gaps")) + " to " +
             std::to_string(num(status[i], "transition_gaps")) + " at " + std::to_string(t) +
             " s, not within " + std::to_string(window_s) + " s after a replay kill");
      }
    }
  }

  void check_replay_kill(const json& e, int index) {
    const size_t l = e["line"].get<size_t>();
    const double tk = kill_time(e);
    const std::string snap = e.value("snapshot", "");
    if (snap.empty()) {
      fail("replay kill " + std::to_string(index) + ": no snapshot copy recorded");
      return;
    }
    const ServiceSnapshotHead head = decode_service_snapshot_head(read_file(snap), snap);
    const SequenceState& st = head.sequences;
    const int64_t n_snap = head.buffer.total_added;
    // The snapshot is on its period: everything stored by (kill - period - 3 s) is in it.
    int64_t stored_before = 0;
    for (size_t i = 0; i < l && i < status.size(); ++i) {
      if (t_of(status[i]) <= tk - snapshot_period_s - 3) {
        stored_before = std::max(stored_before, num(status[i], "transitions_stored"));
      }
    }
    if (n_snap < stored_before) {
      fail("replay kill " + std::to_string(index) + ": snapshot holds " + std::to_string(n_snap) +
           " transitions, but " + std::to_string(stored_before) + " were stored " +
           std::to_string(snapshot_period_s + 3) + " s before the kill");
    }
    // Launch keeps the dead replay's last counters until the new one reports: the first line
    // with the new one's is the first whose counters_from.replay is another process (in
    // records without that key, the first whose stored count differs from the stale one).
    // From there on the restarted replay never reports fewer than its snapshot holds.
    const int64_t stale = num(status[std::min(l, status.size() - 1)], "transitions_stored");
    const int64_t killed_pid = e.value("pid", int64_t{-1});
    auto successor_reported = [&](const json& line) {
      if (!line.contains("counters_from")) return num(line, "transitions_stored") != stale;
      const int64_t from = line["counters_from"].value("replay", int64_t{-1});
      return from != -1 && from != killed_pid;
    };
    size_t ready = status.size();
    for (size_t i = l; i < status.size() && t_of(status[i]) <= tk + window_s; ++i) {
      const int64_t stored = num(status[i], "transitions_stored");
      if (ready == status.size() && successor_reported(status[i])) ready = i;
      if (ready != status.size() && stored < n_snap) {
        fail("replay kill " + std::to_string(index) + ": the restarted replay reports " +
             std::to_string(stored) + " stored, fewer than its snapshot's " +
             std::to_string(n_snap));
        break;
      }
    }
    if (ready == status.size()) {
      fail("replay kill " + std::to_string(index) +
           ": the restarted replay reported nothing within " + std::to_string(window_s) + " s");
      return;
    }
    const size_t end = std::min(line_at(tk + window_s, l), status.size()) - 1;
    const int64_t gaps_new = num(status[end], "transition_gaps") - static_cast<int64_t>(st.gaps);
    // What the spec lets a replay kill cost: what arrived after the snapshot (the dead
    // replay's last stored count minus the snapshot's), plus what the workers sent while no
    // replay took it (published from the kill until the new replay reports), plus two
    // batches a worker for counters up to a status period old.
    const int64_t after_snapshot = stale - n_snap;
    const int64_t in_downtime = num(status[ready], "transitions_published") -
                                num(status[l ? l - 1 : 0], "transitions_published");
    const int64_t n_workers = static_cast<int64_t>(status[l ? l - 1 : 0]["pids"]["workers"].size());
    const int64_t allowed = after_snapshot + in_downtime + 2 * tpm * n_workers;
    const int64_t lost_at_least = gaps_new * tpm;
    if (lost_at_least > allowed) {
      fail("replay kill " + std::to_string(index) + ": " + std::to_string(gaps_new) +
           " batches (>= " + std::to_string(lost_at_least) + " transitions) lost, more than the " +
           std::to_string(allowed) + " that arrived after the snapshot or while no replay ran");
    }
    char row[320];
    std::snprintf(row, sizeof(row),
                  "| %d | replay | %.0f | snapshot %lld, stored %lld | %lld batches lost (%lld "
                  "after the snapshot + %lld sent in downtime allowed) | %.0f s |\n",
                  index, tk, static_cast<long long>(n_snap), static_cast<long long>(stale),
                  static_cast<long long>(gaps_new), static_cast<long long>(after_snapshot),
                  static_cast<long long>(in_downtime), t_of(status[ready]) - tk);
    table << row;
  }

  void check_learner_kill(const json& e, int index, double next_kill_t) {
    const size_t l = e["line"].get<size_t>();
    const double tk = kill_time(e);
    const std::string ckpt_path = e.value("checkpoint", "");
    const std::string resume_path = e.value("resume", "");
    if (ckpt_path.empty() || resume_path.empty()) {
      fail("learner kill " + std::to_string(index) + ": no checkpoint or resume record");
      return;
    }
    const proto::Checkpoint ckpt = read_checkpoint(ckpt_path);
    const int64_t ck_updates = ckpt.learner().updates();
    const json resume = json::parse(read_file(resume_path), nullptr, false);
    if (resume.is_discarded()) {
      fail("learner kill " + std::to_string(index) + ": " + resume_path + " is not JSON");
      return;
    }
    const std::string used = resume.value("checkpoint", "");
    const std::string newest = e.value("checkpoint_name", "");
    if (used.substr(used.find_last_of('/') + 1) != newest) {
      fail("learner kill " + std::to_string(index) + ": resumed from " + used +
           ", not the newest checkpoint at the kill, " + newest);
    }
    if (resume.value("updates", int64_t{-1}) != ck_updates ||
        resume.value("policy_version", uint64_t{0}) != ckpt.learner().policy_version()) {
      fail("learner kill " + std::to_string(index) + ": resumed with " + resume.dump() +
           ", the checkpoint holds " + std::to_string(ck_updates) + " updates, version " +
           std::to_string(ckpt.learner().policy_version()));
    }
    int64_t updates_before = 0, at_kill = 0;
    for (size_t i = 0; i < l && i < status.size(); ++i) {
      at_kill = num(status[i], "updates");
      if (t_of(status[i]) <= tk - checkpoint_period_s - 3) {
        updates_before = std::max(updates_before, at_kill);
      }
    }
    if (updates_before > ck_updates) {
      fail("learner kill " + std::to_string(index) + ": its newest checkpoint holds " +
           std::to_string(ck_updates) + " updates, but " + std::to_string(updates_before) +
           " were reported " + std::to_string(checkpoint_period_s + 3) + " s before the kill");
    }
    const int old_pid = e["pid"].get<int>();
    double back_s = -1;
    for (size_t i = l; i < status.size() && t_of(status[i]) < next_kill_t; ++i) {
      const int pid = status[i]["pids"]["learner"].get<int>();
      const int64_t u = num(status[i], "updates");
      if (pid == old_pid || pid < 0 || u == at_kill) continue;  // the dead learner's last word
      if (u < ck_updates) {
        fail("learner kill " + std::to_string(index) + ": status at " +
             std::to_string(t_of(status[i])) + " s shows " + std::to_string(u) +
             " updates, behind the checkpoint's " + std::to_string(ck_updates));
        break;
      }
      if (back_s < 0) back_s = t_of(status[i]) - tk;
    }
    char row[320];
    std::snprintf(row, sizeof(row),
                  "| %d | learner | %.0f | checkpoint %lld updates (at kill %lld) | resumed at "
                  "%lld, lost %lld updates | %.0f s |\n",
                  index, tk, static_cast<long long>(ck_updates), static_cast<long long>(at_kill),
                  static_cast<long long>(resume.value("updates", int64_t{-1})),
                  static_cast<long long>(at_kill - ck_updates), back_s);
    table << row;
  }

  void check_progress(const json& e, int index) {
    const size_t l = e["line"].get<size_t>();
    if (l == 0 || l > status.size()) return;
    const double tk = kill_time(e);
    const int64_t updates = num(status[l - 1], "updates");
    const int64_t steps = num(status[l - 1], "env_steps");
    const size_t end = line_at(tk + window_s, l);
    if (end >= status.size()) return;  // the soak ended inside the window
    bool moved = false;
    for (size_t i = l; i <= end; ++i) {
      if (num(status[i], "updates") > updates && num(status[i], "env_steps") > steps) moved = true;
    }
    if (!moved) {
      fail("progress: updates or env steps did not rise within " + std::to_string(window_s) +
           " s of kill " + std::to_string(index) + " (" + e["role"].get<std::string>() + ")");
    }
    if (e["role"] != "replay" && e["role"] != "learner") {
      char row[160];
      std::snprintf(row, sizeof(row), "| %d | %s | %.0f | | worker_restarts %lld after | |\n",
                    index, e["role"].get<std::string>().c_str(), tk,
                    static_cast<long long>(num(status[end], "worker_restarts")));
      table << row;
    }
  }

  void check_memory(const std::string& csv, double warmup_s) {
    std::ifstream in(csv);
    if (!in) throw std::runtime_error(csv + ": cannot open");
    std::map<std::string, std::vector<std::pair<double, double>>> by_role;
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string t, role, pid, rss;
      if (!std::getline(ls, t, ',') || !std::getline(ls, role, ',') ||
          !std::getline(ls, pid, ',') || !std::getline(ls, rss, ',')) {
        continue;
      }
      const double time_s = std::stod(t);
      if (time_s >= warmup_s) by_role[role].push_back({time_s, std::stod(rss) / 1024});
    }
    table << "\n| role | samples | max RSS first half (MB) | max RSS second half (MB) |\n"
             "|---|---|---|---|\n";
    for (const auto& [role, samples] : by_role) {
      if (samples.size() < 4) continue;
      const double mid = (samples.front().first + samples.back().first) / 2;
      double first = 0, second = 0;
      for (const auto& [t, mb] : samples) {
        double& half = t < mid ? first : second;
        half = std::max(half, mb);
      }
      char row[160];
      std::snprintf(row, sizeof(row), "| %s | %zu | %.1f | %.1f |\n", role.c_str(), samples.size(),
                    first, second);
      table << row;
      if (second > first * 1.10 + 16) {
        fail("memory: " + role + " grew from " + std::to_string(first) + " MB to " +
             std::to_string(second) + " MB");
      }
    }
  }
};

int run(int argc, char** argv) {
  CLI::App app{"Judge a bench/soak.sh run: gaps, replay and learner recovery, progress, memory"};
  std::string run_dir, soak_dir;
  double window_s = 90, warmup_s = 180;
  app.add_option("--run", run_dir, "The launch's run directory")->required();
  app.add_option("--soak", soak_dir, "bench/soak.sh's record (events.jsonl, memory.csv)")
      ->required();
  app.add_option("--window", window_s, "Seconds after a kill within which recovery must show")
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup_s, "Seconds of memory samples ignored at the start")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    Checker c;
    c.window_s = window_s;
    c.status = read_json_lines(run_dir + "/status.jsonl");
    c.events = read_json_lines(soak_dir + "/events.jsonl");
    const config::ExperimentConfig cfg = load_config_file(run_dir + "/config.pbtxt");
    c.tpm = cfg.dds().transitions_per_message();
    c.snapshot_period_s = cfg.replay().snapshot_period_s();
    c.checkpoint_period_s = cfg.dds().checkpoint_period_s();
    if (c.status.size() < 10) throw std::runtime_error(run_dir + "/status.jsonl: too short");
    c.table << "| kill | role | at (s) | state at the kill | what it cost | back after |\n"
               "|---|---|---|---|---|---|\n";
    c.check_gaps();
    for (size_t k = 0; k < c.events.size(); ++k) {
      const json& e = c.events[k];
      const std::string role = e["role"].get<std::string>();
      double next_learner_kill = 1e18;
      for (size_t j = k + 1; j < c.events.size(); ++j) {
        if (c.events[j]["role"] == "learner") {
          next_learner_kill = c.kill_time(c.events[j]);
          break;
        }
      }
      if (role == "replay") c.check_replay_kill(e, static_cast<int>(k));
      if (role == "learner") c.check_learner_kill(e, static_cast<int>(k), next_learner_kill);
      c.check_progress(e, static_cast<int>(k));
    }
    c.check_memory(soak_dir + "/memory.csv", warmup_s);
    const json& first = c.status.front();
    const json& last = c.status.back();
    std::printf("%s\n", c.table.str().c_str());
    std::printf(
        "soak: %.0f s, %zu kills; updates %lld -> %lld, env steps %lld, stored %lld, "
        "gaps %lld, published %lld, restarts worker %lld replay %lld learner %lld\n",
        t_of(last) - t_of(first), c.events.size(), static_cast<long long>(num(first, "updates")),
        static_cast<long long>(num(last, "updates")),
        static_cast<long long>(num(last, "env_steps")),
        static_cast<long long>(num(last, "transitions_stored")),
        static_cast<long long>(num(last, "transition_gaps")),
        static_cast<long long>(num(last, "transitions_published")),
        static_cast<long long>(num(last, "worker_restarts")),
        static_cast<long long>(num(last, "replay_restarts")),
        static_cast<long long>(num(last, "learner_restarts")));
    // Not a check: what was published and neither stored nor counted as a gap (0 without
    // loss; a killed worker's last sends count from what replay received of it).
    std::printf("published - stored - gaps x %lld = %lld transitions\n",
                static_cast<long long>(c.tpm),
                static_cast<long long>(num(last, "transitions_published") -
                                       num(last, "transitions_stored") -
                                       num(last, "transition_gaps") * c.tpm));
    if (num(last, "updates") <= num(first, "updates")) c.fail("progress: no updates over the soak");
    for (const auto& f : c.failures) std::printf("FAIL %s\n", f.c_str());
    std::printf("%s\n", c.failures.empty() ? "soak: PASS" : "soak: FAIL");
    return c.failures.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "soak_check: %s\n", e.what());
    return 2;
  }
}

}  // namespace
}  // namespace cimarl

int main(int argc, char** argv) {
  try {
    return cimarl::run(argc, argv);
  } catch (...) {  // run() reports std::exception itself
    std::fprintf(stderr, "soak_check: unexpected exception\n");
    return 2;
  }
}
