#include "distributed/learner_service.h"

#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "common/config.h"
#include "common/files.h"
#include "learner/checkpoint.h"

namespace cimarl {
namespace {

constexpr size_t kLagWindow = 1000;

}  // namespace

LearnerService::LearnerService(const ServiceContext& ctx, const dds::Participant& participant,
                               LearnerServiceOptions options)
    : ctx_(ctx),
      options_(std::move(options)),
      driver_(ctx.cfg, ctx.layout, ctx.metric_names, ctx.episode_length,
              TrainingDriverOptions{options_.run_dir, "learner", {}}),
      requests_writer_(participant),
      batches_reader_(participant, reader_options(ctx.cfg, dds::TopicKind::kSampleBatches)),
      weights_writer_(participant),
      status_reader_(participant, reader_options(ctx.cfg, dds::TopicKind::kStatus)),
      progress_reader_(participant, reader_options(ctx.cfg, dds::TopicKind::kWorkerProgress)),
      status_(ctx, participant, "learner", options_.instance_id),
      waitset_(participant) {
  if (options_.learner_id == 0) options_.learner_id = static_cast<uint32_t>(::getpid());
  waitset_.attach(batches_reader_);
  waitset_.attach(status_reader_);
  waitset_.attach(progress_reader_);
  const size_t round = static_cast<size_t>(ctx_.batches_per_round);
  const size_t capacity = 2 * round + static_cast<size_t>(ctx_.cfg.replay().prefetch_batches());
  const size_t slot_floats =
      static_cast<size_t>(ctx_.cfg.train().batch_size()) * ctx_.layout.row_width();
  slots_.assign(capacity, std::vector<float>(slot_floats));
  round_ptrs_.resize(driver_.algorithm().batches_per_round());
  lags_.reserve(kLagWindow);
  if (!options_.run_dir.empty()) {
    make_dirs(options_.run_dir);
    if (options_.resume) resume_from_checkpoint();
    if (!std::filesystem::exists(options_.run_dir + "/config.pbtxt")) {
      write_file_atomic(options_.run_dir + "/config.pbtxt", to_text(ctx_.cfg));
    }
    driver_.open_files();
  }
  start_s_ = last_checkpoint_s_ = last_batch_s_ = monotonic_seconds();
  last_scalars_steps_ = total_env_steps();
  last_scalars_updates_ = driver_.algorithm().updates();
}

LearnerService::~LearnerService() = default;

void LearnerService::resume_from_checkpoint() {
  if (list_checkpoints(options_.run_dir).empty()) return;
  const BusyScope busy(status_);
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(options_.run_dir, &used);
  if (ckpt.algorithm() != ctx_.cfg.algorithm() || ckpt.scenario() != ctx_.cfg.scenario()) {
    throw std::runtime_error(used + ": checkpoint of " + ckpt.algorithm() + " on " +
                             ckpt.scenario() + ", this run is " + ctx_.cfg.algorithm() + " on " +
                             ctx_.cfg.scenario());
  }
  driver_.resume(ckpt);
  for (const auto& w : ckpt.worker_progress()) {
    WorkerReport& r = workers_[{w.worker_id(), w.process_id()}];
    r.episodes = w.episodes();
    r.env_steps = w.env_steps();
  }
  resumed_updates_ = driver_.algorithm().updates();
  resumed_version_ = driver_.algorithm().policy().version();
  write_file_atomic(options_.run_dir + "/learner_resume.json",
                    "{\"checkpoint\": \"" + used +
                        "\", \"updates\": " + std::to_string(resumed_updates_) +
                        ", \"policy_version\": " + std::to_string(resumed_version_) +
                        ", \"episodes\": " + std::to_string(ckpt.episodes()) + "}\n");
  spdlog::info("learner: resumed from {}: {} updates, weight version {}, {} episodes", used,
               resumed_updates_, resumed_version_, ckpt.episodes());
}

int64_t LearnerService::total_episodes() const {
  int64_t n = 0;
  for (const auto& [key, r] : workers_) n += r.episodes;
  return n;
}

int64_t LearnerService::total_env_steps() const {
  int64_t n = 0;
  for (const auto& [key, r] : workers_) n += r.env_steps;
  return n;
}

void LearnerService::publish_weights() {
  const PolicySet& policy = driver_.algorithm().policy();
  const cimarl_msg_PolicyWeights msg =
      dds::borrow_policy_weights(ctx_.identity.run_id, ctx_.identity.fingerprint, policy.version(),
                                 policy.block().data(), policy.block().size());
  // KEEP_LAST 1: a newer version replaces an unsent one, so this does not block for long.
  weights_writer_.write(msg);
  ++weights_published_;
}

void LearnerService::ensure_requests() {
  if (requests_writer_.matched_readers() == 0) return;  // no replay (yet, or any more)
  const uint32_t total = requests_writer_.total_matched_readers();
  const double now = monotonic_seconds();
  const bool new_replay = total != seen_replay_readers_;
  const bool silent =
      outstanding_ > 0 && now - last_batch_s_ > options_.resend_after.count() / 1000.0;
  if (new_replay || silent) {
    // Requests sent before may have gone to a replay that no longer exists.
    if (outstanding_ > 0) {
      ++resends_;
      spdlog::info("learner: {}; asking again for {} batches",
                   new_replay ? "a replay service joined" : "no batch for a while", outstanding_);
    }
    outstanding_ = 0;
    seen_replay_readers_ = total;
    last_batch_s_ = now;
  }
  const uint64_t round = static_cast<uint64_t>(ctx_.batches_per_round);
  const uint64_t target = round + static_cast<uint64_t>(ctx_.cfg.replay().prefetch_batches());
  while (ready_count_ + outstanding_ < target) {
    cimarl_msg_SampleRequest req{};
    req.run_id = const_cast<char*>(ctx_.identity.run_id.c_str());
    req.fingerprint = ctx_.identity.fingerprint;
    req.request_id = next_request_id_++;
    req.learner_id = options_.learner_id;
    req.batch_size = static_cast<uint32_t>(ctx_.cfg.train().batch_size());
    req.n_batches = static_cast<uint32_t>(round);
    if (requests_writer_.write(req) != dds::WriteResult::kWritten) return;  // try next pass
    ++requests_sent_;
    outstanding_ += round;
  }
}

void LearnerService::on_batch(const cimarl_msg_SampleBatch& msg) {
  dds::DropReason reason = dds::validate(msg, ctx_.identity, ctx_.layout,
                                         static_cast<uint32_t>(ctx_.cfg.train().batch_size()));
  // Replay answers a request (at most one round) with batches 0 .. n_batches - 1.
  if (reason == dds::DropReason::kNone &&
      msg.batch_index >= static_cast<uint32_t>(ctx_.batches_per_round)) {
    reason = dds::DropReason::kOutOfRange;
  }
  if (reason != dds::DropReason::kNone) {
    const std::string why = dds::block_size_detail(msg.transitions, ctx_.layout);
    drops_.count(reason, "topic cimarl/sample_batches, request " + std::to_string(msg.request_id) +
                             " batch " + std::to_string(msg.batch_index) +
                             (why.empty() ? "" : ": " + why));
    return;
  }
  if (msg.learner_id != options_.learner_id || ready_count_ == slots_.size()) {
    ++batches_ignored_;
    return;
  }
  const size_t slot = (ready_head_ + ready_count_) % slots_.size();
  // The received rows are the batch: one copy out of the loaned sample.
  std::memcpy(slots_[slot].data(), msg.transitions.rows._buffer,
              msg.transitions.rows._length * sizeof(float));
  ++ready_count_;
  ++batches_received_;
  if (outstanding_ > 0) --outstanding_;
  last_batch_s_ = monotonic_seconds();
}

const float* LearnerService::latest_batch() const {
  if (batches_received_ == 0) return nullptr;
  // Batches fill the slot at ready_head_ + ready_count_ and are used from ready_head_ on, so
  // the slot before that one was filled last.
  return slots_[(ready_head_ + ready_count_ + slots_.size() - 1) % slots_.size()].data();
}

void LearnerService::on_status(const cimarl_msg_Status& msg) {
  if (!accept_status(ctx_, msg, drops_)) return;
  if (std::string(msg.role) == "replay") {
    replay_size_ = msg.replay_size;
    replay_dropped_ = total_drops(msg);
  }
}

// The workers' episode counts come from cimarl/worker_progress only (under --secure, only
// the worker role may write it: deploy/make-security.sh), never from a Status.
void LearnerService::on_progress(const cimarl_msg_WorkerProgress& msg) {
  const dds::DropReason reason =
      dds::validate(msg, ctx_.identity, static_cast<uint32_t>(ctx_.metric_names.size()));
  if (reason != dds::DropReason::kNone) {
    drops_.count(reason, "topic cimarl/worker_progress, worker " + std::to_string(msg.worker_id));
    return;
  }
  const std::pair<uint64_t, int64_t> key{msg.worker_id, msg.process_id};
  auto it = workers_.find(key);
  if (it == workers_.end()) {
    const size_t limit = static_cast<size_t>(ctx_.cfg.limits().max_worker_reports());
    if (workers_.size() >= limit) {  // refused, not evicted: the episode sums stay exact
      drops_.count(dds::DropReason::kOverLimit,
                   "topic cimarl/worker_progress, worker " + std::to_string(msg.worker_id) +
                       " pid " + std::to_string(msg.process_id) + ": " +
                       std::to_string(workers_.size()) +
                       " worker processes known already (limits.max_worker_reports)");
      return;
    }
    it = workers_.emplace(key, WorkerReport{}).first;
  }
  WorkerReport& r = it->second;
  r.episodes = std::max<int64_t>(r.episodes, static_cast<int64_t>(msg.episodes));
  r.env_steps = std::max<int64_t>(r.env_steps, static_cast<int64_t>(msg.env_steps));
  r.episode_return = msg.episode_return;
  r.metrics.assign(msg.episode_metrics._buffer,
                   msg.episode_metrics._buffer + msg.episode_metrics._length);
  const uint64_t version = driver_.algorithm().policy().version();
  const uint64_t lag = version > msg.policy_version ? version - msg.policy_version : 0;
  if (lags_.size() < kLagWindow) {
    lags_.push_back(lag);
  } else {
    lags_[lag_next_] = lag;
    lag_next_ = (lag_next_ + 1) % kLagWindow;
  }
}

void LearnerService::update_round() {
  const int per_update = driver_.algorithm().batches_per_round();
  driver_.update_round([&](int /*update*/) {
    for (int k = 0; k < per_update; ++k) {
      round_ptrs_[k] = slots_[(ready_head_ + k) % slots_.size()].data();
    }
    ready_head_ = (ready_head_ + per_update) % slots_.size();
    ready_count_ -= per_update;
    return round_ptrs_.data();
  });
  publish_weights();
}

int LearnerService::poll(std::chrono::nanoseconds wait) {
  ensure_requests();
  const size_t round = static_cast<size_t>(ctx_.batches_per_round);
  auto take_all = [this] {
    size_t n = 0;
    for (;;) {
      const size_t k =
          batches_reader_.take([this](const cimarl_msg_SampleBatch& m) { on_batch(m); }) +
          status_reader_.take([this](const cimarl_msg_Status& m) { on_status(m); }) +
          progress_reader_.take([this](const cimarl_msg_WorkerProgress& m) { on_progress(m); });
      n += k;
      if (k == 0) return n;
    }
  };
  take_all();
  if (ready_count_ < round && wait.count() > 0) {
    const double t0 = monotonic_seconds();
    waitset_.wait(wait);
    if (first_round_s_ >= 0) wait_s_ += monotonic_seconds() - t0;
    take_all();
  }
  int rounds = 0;
  const double status_period = ctx_.cfg.dds().status_period_ms() / 1000.0;
  while (ready_count_ >= round) {
    if (first_round_s_ < 0) first_round_s_ = monotonic_seconds();
    update_round();
    ++rounds;
    ensure_requests();  // keep replay busy while the next round computes
    take_all();
    // After every round, not once the ready batches run out: a learner slower than the
    // workers (DART episodes on a loaded machine) may always have a round ready, and its
    // evaluations, CSV lines, checkpoints and heartbeat must not wait for that to end.
    // Evaluated before the CSV line so that the line of this episode count shows it.
    {
      const BusyScope busy(status_, driver_.evaluation_due(total_episodes()));
      driver_.maybe_evaluate(total_episodes());
    }
    log_metrics();
    maybe_checkpoint();
    if (monotonic_seconds() - last_status_s_ >= status_period) publish_status();
  }
  return rounds;
}

void LearnerService::log_metrics() {
  const int64_t episodes = total_episodes();
  if (options_.run_dir.empty() || !driver_.take_log_due(episodes)) return;
  // Mean over the workers that reported episodes of each one's recent means.
  EpisodeSummary summary{episodes,
                         total_env_steps(),
                         driver_.algorithm().updates(),
                         monotonic_seconds() - start_s_,
                         0.0,
                         std::vector<double>(ctx_.metric_names.size(), 0.0)};
  int n = 0;
  for (const auto& [key, r] : workers_) {
    if (r.episodes == 0) continue;
    summary.episode_return += r.episode_return;
    for (size_t k = 0; k < r.metrics.size() && k < summary.metrics.size(); ++k) {
      summary.metrics[k] += r.metrics[k];
    }
    ++n;
  }
  if (n > 0) {
    summary.episode_return /= n;
    for (double& m : summary.metrics) m /= n;
  }
  driver_.log(summary);
}

void LearnerService::maybe_checkpoint() {
  if (options_.run_dir.empty()) return;
  const int64_t episodes = total_episodes();
  const double period = ctx_.cfg.dds().checkpoint_period_s();
  const bool due = driver_.take_checkpoint_due(episodes);
  if (due || (period > 0 && monotonic_seconds() - last_checkpoint_s_ >= period)) checkpoint();
}

void LearnerService::checkpoint() {
  if (options_.run_dir.empty()) return;
  const BusyScope busy(status_);
  proto::Checkpoint c = driver_.checkpoint(total_episodes(), total_env_steps());
  for (const auto& [key, r] : workers_) {
    proto::WorkerProgress* w = c.add_worker_progress();
    w->set_worker_id(key.first);
    w->set_process_id(key.second);
    w->set_episodes(r.episodes);
    w->set_env_steps(r.env_steps);
  }
  driver_.save_checkpoint(c);
  ++checkpoints_;
  last_checkpoint_s_ = monotonic_seconds();
}

void LearnerService::publish_status() {
  cimarl_msg_Status& s = status_.message();
  const LearnerCounters c = counters();
  s.updates = static_cast<uint64_t>(c.updates);
  s.policy_version = c.policy_version;
  s.episodes = static_cast<uint64_t>(c.episodes);
  s.env_steps = static_cast<uint64_t>(c.env_steps);
  s.samples_served = c.batches_received * static_cast<uint64_t>(ctx_.cfg.train().batch_size());
  s.queue_depth = ready_count_;
  s.policy_lag_p50 = c.lag.p50;
  s.policy_lag_p90 = c.lag.p90;
  s.policy_lag_max = c.lag.max;
  s.wait_fraction = c.active_s > 0 ? c.wait_s / c.active_s : 0.0;
  s.write_timeouts = requests_writer_.timeouts() + weights_writer_.timeouts();
  const NonFiniteTotals nonfinite = driver_.algorithm().nonfinite();
  s.nonfinite_losses = nonfinite.losses;
  s.nonfinite_gradients = nonfinite.gradients;
  s.nonfinite_weights = nonfinite.weights;
  fill_drops(drops_, s);
  status_.publish();
  last_status_s_ = monotonic_seconds();
  write_system_scalars(c);
}

void LearnerService::write_system_scalars(const LearnerCounters& c) {
  EventFileWriter* tensorboard = driver_.tensorboard();
  if (tensorboard == nullptr) return;
  const double now = monotonic_seconds();
  const double dt = std::max(1e-9, now - (last_scalars_s_ > 0 ? last_scalars_s_ : start_s_));
  const double drops = static_cast<double>(drops_.total());
  std::vector<Scalar> row = {
      {"system/env_steps_per_s", (c.env_steps - last_scalars_steps_) / dt},
      {"system/updates_per_s", (c.updates - last_scalars_updates_) / dt},
      {"system/updates", static_cast<double>(c.updates)},
      {"system/episodes", static_cast<double>(c.episodes)},
      {"system/policy_version", static_cast<double>(c.policy_version)},
      {"system/policy_lag_p50", static_cast<double>(c.lag.p50)},
      {"system/policy_lag_p90", static_cast<double>(c.lag.p90)},
      {"system/policy_lag_max", static_cast<double>(c.lag.max)},
      {"system/learner_wait_fraction", c.active_s > 0 ? c.wait_s / c.active_s : 0.0},
      {"system/batches_received", static_cast<double>(c.batches_received)},
      {"system/batches_ignored", static_cast<double>(c.batches_ignored)},
      {"system/batches_ready", static_cast<double>(ready_count_)},
      {"system/request_resends", static_cast<double>(c.resends)},
      {"system/learner_drops", drops},
      {"system/replay_size", static_cast<double>(replay_size_)},
      {"system/replay_drops", static_cast<double>(replay_dropped_)},
      {"system/write_timeouts",
       static_cast<double>(requests_writer_.timeouts() + weights_writer_.timeouts())},
  };
  tensorboard->add(c.env_steps, std::move(row));
  tensorboard->flush();
  last_scalars_s_ = now;
  last_scalars_steps_ = c.env_steps;
  last_scalars_updates_ = c.updates;
}

void LearnerService::run(const std::atomic<bool>& stop) {
  const double status_period = ctx_.cfg.dds().status_period_ms() / 1000.0;
  publish_weights();
  publish_status();
  while (!stop.load()) {
    poll(std::chrono::milliseconds(20));
    if (monotonic_seconds() - last_status_s_ >= status_period) publish_status();
  }
  checkpoint();
  publish_status();
  driver_.close_tensorboard();  // a lost event stops the role with the file named, not exit 0
  spdlog::info("learner: stopped after {} updates (weight version {})",
               driver_.algorithm().updates(), driver_.algorithm().policy().version());
}

LearnerCounters LearnerService::counters() const {
  LearnerCounters c;
  c.updates = driver_.algorithm().updates();
  c.policy_version = driver_.algorithm().policy().version();
  c.batches_received = batches_received_;
  c.batches_ignored = batches_ignored_;
  c.requests_sent = requests_sent_;
  c.resends = resends_;
  c.weights_published = weights_published_;
  c.checkpoints = checkpoints_;
  c.episodes = total_episodes();
  c.env_steps = total_env_steps();
  c.wait_s = wait_s_;
  c.active_s = first_round_s_ >= 0 ? monotonic_seconds() - first_round_s_ : 0.0;
  c.lag = summarize_lags(lags_);
  c.resumed_updates = resumed_updates_;
  c.resumed_version = resumed_version_;
  c.worker_reports = workers_.size();
  return c;
}

}  // namespace cimarl
