#include "distributed/rollout_service.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <spdlog/spdlog.h>

#include "common/random.h"
#include "common/random_streams.h"
#include "sim/env.h"

namespace cimarl {
namespace {

constexpr size_t kRecentEpisodes = 100;

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

}  // namespace

RolloutService::RolloutService(const ServiceContext& ctx, const dds::Participant& participant,
                               const RolloutServiceOptions& options)
    : ctx_(ctx),
      options_(options),
      transitions_writer_(participant),
      weights_reader_(participant),
      budget_reader_(participant),
      progress_writer_(participant),
      status_(ctx, participant, "worker", options.worker_id),
      waitset_(participant),
      drops_("worker " + std::to_string(options.worker_id)) {
  sim::EnvOptions eo = sim::env_options(ctx_.cfg);
  // Worker 0's first incarnation draws the episodes of the single-process trainer.
  eo.stream_base = streams::env_base(options_.worker_id, options_.incarnation);
  PolicyShape ps{ctx_.layout.n_agents, ctx_.layout.obs_dim, ctx_.layout.act_dim,
                 ctx_.cfg.network().hidden(), ctx_.cfg.network().layers()};
  ps.action_mode = action_mode_for(ctx_.cfg.algorithm());  // maac: one-hot categorical actions
  const uint64_t stream = streams::rollout(options_.worker_id, options_.incarnation);
  worker_ =
      std::make_unique<RolloutWorker>(sim::make_env(eo), ps, ctx_.cfg.train().gumbel_temperature(),
                                      Rng::derive(ctx_.cfg.seed(), stream), eo.threads);
  if (worker_->env().spec().metric_names != ctx_.metric_names) {
    throw std::runtime_error("worker " + std::to_string(options_.worker_id) + ": scenario '" +
                             ctx_.cfg.scenario() +
                             "' built an env whose metrics differ from its spec");
  }
  recent_return_.reserve(kRecentEpisodes);
  recent_metrics_.reserve(kRecentEpisodes * ctx_.metric_names.size());
  status_metrics_.assign(ctx_.metric_names.size(), 0.0);
  // A message goes out once transitions_per_message rows are pending, so at most one step's
  // rows fewer than that can be pending before a step.
  const size_t capacity =
      static_cast<size_t>(ctx_.cfg.dds().transitions_per_message()) + worker_->num_envs() - 1;
  pending_rows_.resize(capacity * ctx_.layout.row_width());
  next_weights_.resize(worker_->policy().num_params());
  waitset_.attach(weights_reader_);
  waitset_.attach(budget_reader_);
  if (!options_.run_dir.empty()) {
    tensorboard_ = std::make_unique<EventFileWriter>(options_.run_dir + "/tb/worker" +
                                                     std::to_string(options_.worker_id));
  }
  last_scalars_s_ = monotonic_seconds();
  started_s_ = last_scalars_s_;
}

RolloutService::~RolloutService() = default;

void RolloutService::on_weights(const cimarl_msg_PolicyWeights& msg,
                                const dds_sample_info_t& info) {
  const dds::DropReason reason =
      dds::validate(msg, ctx_.identity, static_cast<uint32_t>(worker_->policy().num_params()));
  if (reason != dds::DropReason::kNone) {
    drops_.count(reason, "topic cimarl/policy_weights, version " + std::to_string(msg.version));
    return;
  }
  std::copy_n(msg.params._buffer, msg.num_params, next_weights_.data());
  next_version_ = msg.version;
  next_sent_ns_ = info.source_timestamp;
  weights_waiting_ = true;
  ++weights_received_;
}

// Only replay writes cimarl/insert_budget (under --secure, only the replay role may:
// deploy/make-security.sh); a Status, whoever writes it, sets nothing.
void RolloutService::on_budget(const cimarl_msg_InsertBudget& msg) {
  const dds::DropReason reason = dds::validate(msg, ctx_.identity);
  if (reason != dds::DropReason::kNone) {
    drops_.count(reason, "topic cimarl/insert_budget, replay " + std::to_string(msg.instance_id));
    return;
  }
  set_budget(msg.budget);
}

void RolloutService::set_budget(uint64_t budget) {
  has_budget_ = true;
  budget_ = budget;
  published_at_budget_ = published_;
}

void RolloutService::take_messages() {
  weights_reader_.take([this](const cimarl_msg_PolicyWeights& m, const dds_sample_info_t& info) {
    on_weights(m, info);
  });
  budget_reader_.take([this](const cimarl_msg_InsertBudget& m) { on_budget(m); });
  if (weights_waiting_) {  // between steps: the next step acts with the new actors
    worker_->set_policy(next_weights_, next_version_);
    weights_waiting_ = false;
    if (!has_weights_) {
      spdlog::info("worker {}: got weights version {}", options_.worker_id, next_version_);
    }
    write_weights_scalars();
    has_weights_ = true;
  }
}

bool RolloutService::may_publish(uint32_t rows) const {
  if (transitions_writer_.matched_readers() == 0) return false;  // nobody would store it
  if (!options_.follow_insert_budget || ctx_.cfg.replay().max_unserved_rounds() == 0) return true;
  if (!has_budget_) return false;
  const uint64_t used = published_ - published_at_budget_;
  return used + rows <= budget_ || (used == 0 && budget_ > 0);
}

bool RolloutService::publish_pending(const std::atomic<bool>& stop, int max_attempts) {
  if (pending_count_ == 0) return true;
  cimarl_msg_TransitionBatch msg{};
  msg.run_id = const_cast<char*>(ctx_.identity.run_id.c_str());
  msg.fingerprint = ctx_.identity.fingerprint;
  msg.worker_id = options_.worker_id;
  msg.sequence_number = sequence_number_;
  msg.policy_version = pending_version_;
  msg.transitions = dds::borrow_rows(ctx_.layout, pending_rows_.data(), pending_count_);
  bool written = false;
  for (int attempt = 0; !written; ++attempt) {
    written = transitions_writer_.write(msg) == dds::WriteResult::kWritten;
    if (written) break;
    // Back pressure (KEEP_ALL): keep trying unless stopping or out of attempts.
    if (max_attempts > 0 ? attempt + 1 >= max_attempts : stop.load()) break;
  }
  if (!written) return false;
  ++sequence_number_;
  ++messages_;
  published_ += pending_count_;
  pending_count_ = 0;
  return true;
}

bool RolloutService::poll(std::chrono::nanoseconds wait, const std::atomic<bool>& stop) {
  take_messages();
  const uint32_t tpm = static_cast<uint32_t>(ctx_.cfg.dds().transitions_per_message());
  if (pending_count_ >= tpm) {
    if (!may_publish(pending_count_)) {
      waitset_.wait(wait);
      return false;
    }
    // One attempt (a write blocks up to max_blocking_time under back pressure): the caller
    // publishes its status between attempts instead of waiting here for replay.
    if (!publish_pending(stop, 1)) return false;
    take_messages();
  }
  if (!has_weights_) {
    waitset_.wait(wait);
    return false;
  }
  if (pending_count_ == 0) pending_version_ = worker_->policy().version();
  worker_->step(pending_rows_.data() +
                static_cast<size_t>(pending_count_) * ctx_.layout.row_width());
  const uint32_t n = static_cast<uint32_t>(worker_->num_envs());
  pending_count_ += n;
  env_steps_ += n;
  const size_t n_metrics = ctx_.metric_names.size();
  for (const auto& ep : worker_->finished()) {
    ++episodes_;
    if (recent_return_.size() < kRecentEpisodes) {
      recent_return_.push_back(ep.episode_return);
      recent_metrics_.insert(recent_metrics_.end(), ep.metrics.begin(), ep.metrics.end());
    } else {
      recent_return_[recent_next_] = ep.episode_return;
      std::copy(ep.metrics.begin(), ep.metrics.end(),
                recent_metrics_.begin() + static_cast<std::ptrdiff_t>(recent_next_ * n_metrics));
      recent_next_ = (recent_next_ + 1) % kRecentEpisodes;
    }
  }
  return true;
}

void RolloutService::recent_metric_means(double* out) const {
  const size_t n_metrics = ctx_.metric_names.size();
  const size_t episodes = recent_return_.size();
  for (size_t k = 0; k < n_metrics; ++k) {
    double sum = 0;
    for (size_t e = 0; e < episodes; ++e) sum += recent_metrics_[e * n_metrics + k];
    out[k] = episodes == 0 ? 0.0 : sum / episodes;
  }
}

bool RolloutService::flush(const std::atomic<bool>& stop) { return publish_pending(stop, 0); }

void RolloutService::publish_progress() {
  cimarl_msg_WorkerProgress p{};
  p.run_id = const_cast<char*>(ctx_.identity.run_id.c_str());
  p.fingerprint = ctx_.identity.fingerprint;
  p.worker_id = options_.worker_id;
  p.process_id = static_cast<int32_t>(::getpid());
  p.episodes = episodes_;
  p.env_steps = env_steps_;
  p.policy_version = worker_->policy().version();
  p.episode_return = mean(recent_return_);
  p.episode_metrics = dds::borrow_sequence(status_metrics_.data(), status_metrics_.size());
  progress_writer_.write(p);  // KEEP_LAST 1 per process: the next one replaces it
}

void RolloutService::publish_status() {
  cimarl_msg_Status& s = status_.message();
  s.env_steps = env_steps_;
  s.episodes = episodes_;
  s.transitions_published = published_;
  s.policy_version = worker_->policy().version();
  s.queue_depth = pending_count_;
  s.write_timeouts = transitions_writer_.timeouts();
  s.episode_return = mean(recent_return_);
  recent_metric_means(status_metrics_.data());
  s.episode_metrics = dds::borrow_sequence(status_metrics_.data(), status_metrics_.size());
  fill_drops(drops_, s);
  status_.publish();
  publish_progress();  // after recent_metric_means: the same means
  last_status_s_ = monotonic_seconds();
  write_scalars();
}

void RolloutService::write_scalars() {
  if (tensorboard_ == nullptr) return;
  const double now = monotonic_seconds();
  const double dt = std::max(1e-9, now - last_scalars_s_);
  std::vector<Scalar> row;
  if (!recent_return_.empty()) {  // means over the recent episodes, as in the Status
    row.push_back({"train/return", mean(recent_return_)});
    for (size_t k = 0; k < ctx_.metric_names.size(); ++k) {
      row.push_back({"train/" + ctx_.metric_names[k], status_metrics_[k]});
    }
  }
  const double drops = static_cast<double>(drops_.total());
  row.insert(row.end(),
             {{"system/env_steps_per_s", (env_steps_ - last_scalars_steps_) / dt},
              {"system/episodes", static_cast<double>(episodes_)},
              {"system/transitions_published", static_cast<double>(published_)},
              {"system/messages_published", static_cast<double>(messages_)},
              {"system/transitions_pending", static_cast<double>(pending_count_)},
              {"system/write_timeouts", static_cast<double>(transitions_writer_.timeouts())},
              {"system/policy_version", static_cast<double>(worker_->policy().version())},
              {"system/weights_received", static_cast<double>(weights_received_)},
              {"system/worker_drops", drops}});
  tensorboard_->check();  // an earlier event that could not be written stops the worker
  tensorboard_->add(static_cast<int64_t>(env_steps_), std::move(row));
  tensorboard_->flush();
  last_scalars_s_ = now;
  last_scalars_steps_ = env_steps_;
}

void RolloutService::write_weights_scalars() {
  if (tensorboard_ == nullptr) return;
  // Writer and reader share a clock on one machine; across hosts only as well as theirs agree.
  const double latency_ms = static_cast<double>(dds_time() - next_sent_ns_) / 1e6;
  tensorboard_->add(static_cast<int64_t>(next_version_), {{"weights/latency_ms", latency_ms}});
  if (!has_weights_) {
    tensorboard_->add(static_cast<int64_t>(env_steps_),
                      {{"system/seconds_to_first_weights", monotonic_seconds() - started_s_}});
  }
}

void RolloutService::run(const std::atomic<bool>& stop) {
  const double status_period = ctx_.cfg.dds().status_period_ms() / 1000.0;
  publish_status();
  while (!stop.load()) {
    if (options_.max_episodes >= 0 && episodes_ >= static_cast<uint64_t>(options_.max_episodes)) {
      // Its share of the run's episodes is done: hand over what it holds, then only report.
      if (pending_count_ > 0 && transitions_writer_.matched_readers() > 0) publish_pending(stop, 1);
      take_messages();
      waitset_.wait(std::chrono::milliseconds(5));
    } else {
      poll(std::chrono::milliseconds(5), stop);
    }
    if (monotonic_seconds() - last_status_s_ >= status_period) publish_status();
  }
  // The rows stepped since the last message are published too (bounded: replay may be gone).
  if (pending_count_ > 0 && transitions_writer_.matched_readers() > 0) publish_pending(stop, 5);
  publish_status();
  if (tensorboard_ != nullptr) {
    tensorboard_->close();
    tensorboard_->check();
  }
}

RolloutCounters RolloutService::counters() const {
  RolloutCounters c;
  c.env_steps = env_steps_;
  c.episodes = episodes_;
  c.transitions_published = published_;
  c.messages_published = messages_;
  c.write_timeouts = transitions_writer_.timeouts();
  c.policy_version = worker_->policy().version();
  c.weights_received = weights_received_;
  c.has_weights = has_weights_;
  c.has_budget = has_budget_;
  c.insert_budget = budget_;
  c.recent_return = mean(recent_return_);
  c.recent_metrics.resize(ctx_.metric_names.size());
  recent_metric_means(c.recent_metrics.data());
  return c;
}

}  // namespace cimarl
