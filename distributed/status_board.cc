#include "distributed/status_board.h"

#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "common/files.h"
#include "replay/service_snapshot.h"

namespace cimarl {
namespace {

// The snapshot's head (sequence state and buffer header) fits in this prefix for up to
// 16,000 workers; a longer head is not read, and replay's counts are then not used.
constexpr size_t kSnapshotHeadBytes = size_t{1} << 20;

}  // namespace

nlohmann::json to_json(const StatusLine& s) {
  nlohmann::json j;
  j["time_s"] = s.time_s;
  j["env_steps"] = s.env_steps;
  j["episodes"] = s.episodes;
  j["transitions_published"] = s.transitions_published;
  j["transitions_stored"] = s.transitions_stored;
  j["transition_gaps"] = s.transition_gaps;
  j["replay_size"] = s.replay_size;
  j["samples_served"] = s.samples_served;
  j["updates"] = s.updates;
  j["policy_version"] = s.policy_version;
  j["policy_lag"] = {
      {"p50", s.policy_lag.p50}, {"p90", s.policy_lag.p90}, {"max", s.policy_lag.max}};
  j["learner_wait_fraction"] = s.learner_wait_fraction;
  // Learner steps that met non-finite values (a restarted learner counts from 0 again).
  j["nonfinite"] = {{"losses", s.nonfinite_losses},
                    {"gradients", s.nonfinite_gradients},
                    {"weights", s.nonfinite_weights}};
  j["episode_return"] = s.episode_return;
  // One key per metric of the scenario: episode_coverage, episode_distance, ...
  for (const auto& [name, mean] : s.episode_metrics) j["episode_" + name] = mean;
  j["worker_restarts"] = s.worker_restarts;
  j["replay_restarts"] = s.replay_restarts;
  j["learner_restarts"] = s.learner_restarts;
  nlohmann::json dropped = nlohmann::json::object();
  for (const auto& [reason, n] : s.dropped) dropped[reason] = n;
  j["dropped"] = dropped;
  j["security_refused"] = {{"handshakes", s.security_handshakes_refused},
                           {"permissions", s.security_permissions_refused}};
  j["pids"] = {{"replay", s.replay_pid}, {"learner", s.learner_pid}, {"workers", s.worker_pids}};
  j["status_age_s"] = {{"replay", s.replay_status_age_s}, {"learner", s.learner_status_age_s}};
  j["counters_from"] = {{"replay", s.replay_counters_pid},
                        {"learner", s.learner_counters_pid},
                        {"workers", s.worker_counters_pids}};
  return j;
}

StatusBoard::StatusBoard(std::vector<std::string> metric_names, size_t max_sources,
                         std::vector<uint32_t> worker_ids)
    : metric_names_(std::move(metric_names)),
      max_sources_(max_sources),
      worker_ids_(std::move(worker_ids)) {}

bool StatusBoard::record(const cimarl_msg_Status& m, double now_s, dds::DropCounter& refusals) {
  if (m.busy) return false;
  const Key key{m.role != nullptr ? m.role : "", m.instance_id, m.process_id};
  auto it = statuses_.find(key);
  if (it == statuses_.end()) {
    if (statuses_.size() >= max_sources_) {
      refusals.count(dds::DropReason::kOverLimit,
                     "topic cimarl/status, role " + key.role + " instance " +
                         std::to_string(key.instance_id) + " pid " + std::to_string(key.pid) +
                         ": " + std::to_string(statuses_.size()) +
                         " status sources known already (limits.max_status_sources)");
      return false;
    }
    it = statuses_.emplace(key, Copy{}).first;
  }
  Copy& copy = it->second;
  copy.msg = m;
  copy.msg.run_id = copy.msg.experiment = copy.msg.role = nullptr;
  copy.episode_metrics.assign(m.episode_metrics._buffer,
                              m.episode_metrics._buffer + m.episode_metrics._length);
  copy.msg.episode_metrics = {};
  copy.received_s = now_s;
  return true;
}

void StatusBoard::set_replay_start(std::optional<std::map<uint32_t, uint64_t>> received_by_worker) {
  replay_start_ = std::move(received_by_worker);
  replay_received_.clear();
}

void StatusBoard::replay_saw(const std::map<uint32_t, uint64_t>& received_by_worker) {
  if (!replay_start_) return;
  for (const uint32_t id : worker_ids_) {
    const auto now = received_by_worker.find(id);
    if (now == received_by_worker.end()) continue;
    const auto start = replay_start_->find(id);
    const uint64_t from = start == replay_start_->end() ? 0 : start->second;
    // A restarted replay counts from its snapshot again: the largest count stands.
    if (now->second > from) {
      uint64_t& kept = replay_received_[id];
      kept = std::max(kept, now->second - from);
    }
  }
}

std::map<StatusBoard::Key, StatusBoard::Copy>::const_iterator StatusBoard::latest(
    const std::string& role) const {
  auto best = statuses_.end();
  for (auto it = statuses_.begin(); it != statuses_.end(); ++it) {
    if (it->first.role != role) continue;
    if (best == statuses_.end() || it->second.received_s > best->second.received_s) best = it;
  }
  return best;
}

uint64_t StatusBoard::episodes() const {
  uint64_t n = 0;
  for (const auto& [key, s] : statuses_) {
    if (key.role == "worker") n += s.msg.episodes;
  }
  return n;
}

uint64_t StatusBoard::transitions_published() const {
  std::map<uint64_t, uint64_t> by_id;  // instance id: the sum over its processes
  for (const auto& [key, s] : statuses_) {
    if (key.role == "worker") by_id[key.instance_id] += s.msg.transitions_published;
  }
  for (const auto& [id, received] : replay_received_) {
    uint64_t& published = by_id[id];
    published = std::max(published, received);
  }
  uint64_t n = 0;
  for (const auto& [id, published] : by_id) n += published;
  return n;
}

uint64_t StatusBoard::transitions_stored() const {
  const auto replay = latest("replay");
  return replay == statuses_.end() ? 0 : replay->second.msg.transitions_stored;
}

StatusLine StatusBoard::line(double now_s, const dds::DropCounter& own_refusals,
                             uint64_t own_handshakes_refused,
                             uint64_t own_permissions_refused) const {
  StatusLine s;
  // Workers: sums over every process, means over each worker id's latest that ran episodes.
  std::map<uint64_t, const Copy*> latest_worker;
  for (const auto& [key, c] : statuses_) {
    if (key.role != "worker") continue;
    s.env_steps += c.msg.env_steps;
    s.episodes += c.msg.episodes;
    s.worker_counters_pids.push_back(key.pid);
    const Copy*& lw = latest_worker[key.instance_id];
    if (lw == nullptr || c.received_s > lw->received_s) lw = &c;
  }
  s.transitions_published = transitions_published();
  std::vector<double> metrics(metric_names_.size(), 0.0);
  double ret = 0;
  int reporting = 0;
  for (const auto& [id, c] : latest_worker) {
    if (c->msg.episodes == 0) continue;
    ret += c->msg.episode_return;
    for (size_t k = 0; k < c->episode_metrics.size() && k < metrics.size(); ++k) {
      metrics[k] += c->episode_metrics[k];
    }
    ++reporting;
  }
  s.episode_return = reporting > 0 ? ret / reporting : 0.0;
  for (size_t k = 0; k < metrics.size(); ++k) {
    s.episode_metrics.emplace_back(metric_names_[k], reporting > 0 ? metrics[k] / reporting : 0.0);
  }

  const auto replay = latest("replay");
  if (replay != statuses_.end()) {
    const cimarl_msg_Status& m = replay->second.msg;
    s.transitions_stored = m.transitions_stored;
    s.transition_gaps = m.transition_gaps;
    s.replay_size = m.replay_size;
    s.samples_served = m.samples_served;
    s.replay_status_age_s = now_s - replay->second.received_s;
    s.replay_counters_pid = replay->first.pid;
  }
  const auto learner = latest("learner");
  if (learner != statuses_.end()) {
    const cimarl_msg_Status& m = learner->second.msg;
    s.updates = m.updates;
    s.policy_version = m.policy_version;
    s.policy_lag = {m.policy_lag_p50, m.policy_lag_p90, m.policy_lag_max};
    s.learner_wait_fraction = m.wait_fraction;
    s.nonfinite_losses = m.nonfinite_losses;
    s.nonfinite_gradients = m.nonfinite_gradients;
    s.nonfinite_weights = m.nonfinite_weights;
    s.learner_status_age_s = now_s - learner->second.received_s;
    s.learner_counters_pid = learner->first.pid;
  }

  // Over all roles' statuses and launch's own refusals, one count per reason.
  for (const StatusDropField& f : kStatusDropFields) {
    uint64_t n = own_refusals.count_of(f.reason);
    for (const auto& [key, c] : statuses_) n += c.msg.*f.count;
    s.dropped.emplace_back(dds::drop_reason_name(f.reason), n);
  }
  s.security_handshakes_refused = own_handshakes_refused;
  s.security_permissions_refused = own_permissions_refused;
  for (const auto& [key, c] : statuses_) {
    s.security_handshakes_refused += c.msg.security_handshakes_refused;
    s.security_permissions_refused += c.msg.security_permissions_refused;
  }
  return s;
}

std::optional<std::map<uint32_t, uint64_t>> read_replay_worker_report(const std::string& path,
                                                                      double not_before_unix_s) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(path));
    if (j.at("time_unix_s").get<double>() < not_before_unix_s) return std::nullopt;
    std::map<uint32_t, uint64_t> out;
    for (const nlohmann::json& w : j.at("workers")) {
      out[w.at("worker_id").get<uint32_t>()] = w.at("transitions").get<uint64_t>();
    }
    return out;
  } catch (const std::exception&) {
    return std::nullopt;  // missing, being replaced, or not the replay's
  }
}

std::optional<std::map<uint32_t, uint64_t>> read_snapshot_worker_counts(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return std::map<uint32_t, uint64_t>{};
  try {
    std::ifstream in(path, std::ios::binary);
    if (!in) return std::nullopt;
    std::string head(kSnapshotHeadBytes, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    const ServiceSnapshotHead decoded = decode_service_snapshot_head(head, path);
    std::map<uint32_t, uint64_t> out;
    for (const auto& [id, w] : decoded.sequences.workers) out[id] = w.transitions;
    return out;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace cimarl
