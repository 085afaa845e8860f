// What `cimarl launch` knows of its run from the processes' Status messages: the latest
// counters of each process, typed, and the line of <run>/status.jsonl made of them
// (docs/distributed.md, "status.jsonl"), which is where they become JSON. Each line names the
// processes whose counters it carries (`counters_from`), so that a killed replay's or
// learner's last counters, which stand until its successor reports, are not guessed.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/dds/messages.h"
#include "common/dds/validation.h"
#include "distributed/service_context.h"

namespace cimarl {

// One line of status.jsonl; to_json() gives its keys.
struct StatusLine {
  double time_s = 0;  // since the launch began
  // Over the worker processes (dead ones at their last report, transitions_published
  // raised to what replay received of a worker id of the launch, StatusBoard::replay_saw).
  uint64_t env_steps = 0, episodes = 0, transitions_published = 0;
  // The replay's and the learner's latest.
  uint64_t transitions_stored = 0, transition_gaps = 0, replay_size = 0, samples_served = 0;
  uint64_t updates = 0, policy_version = 0;
  LagSummary policy_lag;
  double learner_wait_fraction = 0;
  uint64_t nonfinite_losses = 0, nonfinite_gradients = 0, nonfinite_weights = 0;
  // Means over the workers (each worker id's latest process) that ran an episode.
  double episode_return = 0;
  std::vector<std::pair<std::string, double>> episode_metrics;  // metric name, mean
  int worker_restarts = 0, replay_restarts = 0, learner_restarts = 0;
  std::vector<std::pair<std::string, uint64_t>> dropped;  // reason name, over all and launch
  uint64_t security_handshakes_refused = 0, security_permissions_refused = 0;
  // The children running now (-1: none).
  int64_t replay_pid = -1, learner_pid = -1;
  std::vector<int64_t> worker_pids;
  // Seconds since the replay and learner counters above were received; -1: none yet.
  double replay_status_age_s = -1, learner_status_age_s = -1;
  // The processes whose counters the line carries (-1: none yet); the worker sums are over
  // every worker process listed.
  int64_t replay_counters_pid = -1, learner_counters_pid = -1;
  std::vector<int64_t> worker_counters_pids;
};

// status.jsonl's object: the fields above under their keys (policy_lag {p50,p90,max},
// nonfinite {losses,gradients,weights}, episode_<metric>, dropped {<reason>},
// security_refused {handshakes,permissions}, pids {replay,learner,workers},
// status_age_s {replay,learner}, counters_from {replay,learner,workers}).
nlohmann::json to_json(const StatusLine& line);

class StatusBoard {
 public:
  // `metric_names`: the scenario's (Status.episode_metrics in this order); `max_sources`:
  // limits.max_status_sources; `worker_ids`: the launch's workers.
  StatusBoard(std::vector<std::string> metric_names, size_t max_sources,
              std::vector<uint32_t> worker_ids);

  // Keeps an accepted Status (accept_status) received at `now_s` as its process's latest.
  // A busy one is not kept (its counters may predate a restore). A process past max_sources
  // is refused, not another evicted, so that sums over processes stay exact; the refusal is
  // counted in `refusals` (over_limit). Returns whether it was kept.
  bool record(const cimarl_msg_Status& m, double now_s, dds::DropCounter& refusals);

  // Replay's count of the transitions it received of each worker id (its replay_workers.json)
  // and what the replay started from (its snapshot when the launch began; nullopt: unknown,
  // then replay's counts are not used). A worker killed between two statuses sent
  // transitions its last status does not count; replay's count, less the start, does.
  void set_replay_start(std::optional<std::map<uint32_t, uint64_t>> received_by_worker);
  void replay_saw(const std::map<uint32_t, uint64_t>& received_by_worker);

  // The sums of the workers' statuses (the main loop's stop rule) and the corrected
  // transitions_published, without building a line.
  uint64_t episodes() const;
  uint64_t transitions_published() const;
  uint64_t transitions_stored() const;

  // The line at `now_s` from the statuses kept, launch's own refusals and DDS Security
  // refusals; time_s, restarts and pids are the caller's (the Supervisor's) to fill.
  StatusLine line(double now_s, const dds::DropCounter& own_refusals,
                  uint64_t own_handshakes_refused, uint64_t own_permissions_refused) const;

  size_t sources() const { return statuses_.size(); }

 private:
  struct Key {
    std::string role;
    uint64_t instance_id;
    int64_t pid;
    bool operator<(const Key& o) const {
      return std::tie(role, instance_id, pid) < std::tie(o.role, o.instance_id, o.pid);
    }
  };
  struct Copy {
    cimarl_msg_Status msg{};              // strings and sequences cleared: only numbers kept
    std::vector<double> episode_metrics;  // msg.episode_metrics, copied
    double received_s = 0;
  };
  // The latest status of `role` by receipt, or the end.
  std::map<Key, Copy>::const_iterator latest(const std::string& role) const;

  std::vector<std::string> metric_names_;
  size_t max_sources_;
  std::vector<uint32_t> worker_ids_;
  std::map<Key, Copy> statuses_;
  std::optional<std::map<uint32_t, uint64_t>> replay_start_;
  std::map<uint32_t, uint64_t> replay_received_;  // largest count since the start, per id
};

// The transitions replay received of each worker id by its report (<run>/replay_workers.json,
// distributed/replay_service.h) if that was written at or after `not_before_unix_s`; nullopt
// when it is missing, older, or unreadable.
std::optional<std::map<uint32_t, uint64_t>> read_replay_worker_report(const std::string& path,
                                                                      double not_before_unix_s);
// The same from a replay snapshot (<run>/replay_service.snapshot): what a replay restoring it
// starts from. {} when there is no file; nullopt when it cannot be decoded.
std::optional<std::map<uint32_t, uint64_t>> read_snapshot_worker_counts(const std::string& path);

}  // namespace cimarl
