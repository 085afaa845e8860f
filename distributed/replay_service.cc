#include "distributed/replay_service.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "common/checksum.h"
#include "common/files.h"
#include "common/random_streams.h"
#include "replay/service_snapshot.h"

namespace cimarl {
namespace {

constexpr int kServeWriteAttempts = 3;
constexpr double kBudgetMinPeriodS = 0.002;
constexpr double kWorkerReportPeriodS = 1.0;

// Wall clock, so that a test can line the report up with its own clock.
double realtime_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

ReplayService::ReplayService(const ServiceContext& ctx, const dds::Participant& participant,
                             ReplayServiceOptions options)
    : ctx_(ctx),
      options_(std::move(options)),
      transitions_reader_(participant, reader_options(ctx.cfg, dds::TopicKind::kTransitions)),
      requests_reader_(participant, reader_options(ctx.cfg, dds::TopicKind::kSampleRequests)),
      batches_writer_(participant),
      budget_writer_(participant),
      status_(ctx, participant, "replay", options_.instance_id),
      waitset_(participant),
      buffer_(ctx.layout, ctx.cfg.train().replay_capacity()),
      limiter_(RateLimiter::from_config(ctx.cfg, ctx.episode_length, ctx.batches_per_round)),
      sample_rng_(Rng::derive(ctx.cfg.seed(), streams::kReplaySample)),
      sequences_(static_cast<size_t>(ctx.cfg.limits().max_tracked_workers())),
      pending_(static_cast<size_t>(ctx.cfg.limits().max_pending_requests()),
               static_cast<size_t>(ctx.cfg.limits().max_pending_requests_per_learner())) {
  waitset_.attach(transitions_reader_);
  waitset_.attach(requests_reader_);
  if (options_.restore && !options_.run_dir.empty()) restore_snapshot();
  last_snapshot_s_ = monotonic_seconds();
}

ReplayService::~ReplayService() = default;

std::string ReplayService::snapshot_path() const {
  return options_.run_dir + "/replay_service.snapshot";
}

void ReplayService::restore_snapshot() {
  const BusyScope busy(status_);
  const std::string path = snapshot_path();
  if (!std::filesystem::exists(path)) return;
  try {
    require_inside(options_.run_dir, path);  // never a link planted in the run to elsewhere
    ServiceSnapshot restored = decode_service_snapshot(read_file(path), ctx_.layout,
                                                       ctx_.cfg.train().replay_capacity(), path);
    buffer_ = std::move(restored.buffer);
    SequenceState& seq = restored.sequences;
    sequences_.restore(std::move(seq.workers), seq.gaps, seq.repeats, seq.restarts);
    transitions_restored_ = static_cast<uint64_t>(buffer_.total_added());
    // Rounds the old process allowed are not granted again: the learner has had them.
    batches_credit_offset_ = batches_allowed();
    spdlog::info("replay: restored {} transitions ({} held) from {}", buffer_.total_added(),
                 buffer_.size(), path);
  } catch (const std::exception& e) {
    spdlog::warn("replay: snapshot refused, starting empty: {}", e.what());
  }
}

void ReplayService::snapshot() {
  const BusyScope busy(status_);
  if (options_.run_dir.empty()) return;
  const double t0 = monotonic_seconds();
  const std::string out = encode_service_snapshot_head(
      {sequences_.gaps(), sequences_.repeats(), sequences_.restarts(), sequences_.workers()},
      buffer_);
  make_dirs(options_.run_dir);
  write_file_atomic(snapshot_path(), {out, buffer_.serialized_rows()});
  ++snapshots_;
  last_snapshot_s_ = monotonic_seconds();
  spdlog::info("replay: snapshot of {} transitions ({:.1f} MB) in {:.3f} s", buffer_.size(),
               (out.size() + buffer_.serialized_rows().size()) / 1e6, last_snapshot_s_ - t0);
}

uint64_t ReplayService::batches_allowed() const {
  return limiter_.batches_allowed(buffer_.total_added());
}

uint64_t ReplayService::compute_insert_budget() const {
  return limiter_.insert_budget(buffer_.total_added(), batches_served_ + batches_credit_offset_,
                                ctx_.cfg.replay().max_unserved_rounds());
}

void ReplayService::on_transitions(const cimarl_msg_TransitionBatch& msg) {
  const dds::DropReason reason = dds::validate(msg, ctx_.identity, ctx_.layout);
  if (reason != dds::DropReason::kNone) {
    const std::string why = dds::block_size_detail(msg.transitions, ctx_.layout);
    drops_.count(reason, "topic cimarl/transitions, worker " + std::to_string(msg.worker_id) +
                             (why.empty() ? "" : ": " + why));
    return;
  }
  if (!sequences_.admits(msg.worker_id)) {
    drops_.count(dds::DropReason::kOverLimit,
                 "topic cimarl/transitions, worker " + std::to_string(msg.worker_id) + ": " +
                     std::to_string(sequences_.size()) +
                     " workers tracked already (limits.max_tracked_workers)");
    return;
  }
  sequences_.observe(msg.worker_id, msg.sequence_number, msg.transitions.count, msg.policy_version);
  // Straight from the loaned sample into the ring: the wire rows are the ring's rows (one
  // memcpy, two when the ring wraps).
  buffer_.add(msg.transitions.rows._buffer, msg.transitions.count);
}

void ReplayService::on_request(const cimarl_msg_SampleRequest& msg) {
  const std::string origin =
      "topic cimarl/sample_requests, learner " + std::to_string(msg.learner_id);
  if (const dds::DropReason reason = dds::validate(msg, ctx_.identity);
      reason != dds::DropReason::kNone) {
    drops_.count(reason, origin);
    return;
  }
  // A learner of this run asks for rounds of train.batch_size transitions (anything else it
  // would drop as bad_size), one round per request.
  const uint32_t batch_size = static_cast<uint32_t>(ctx_.cfg.train().batch_size());
  const uint32_t round = static_cast<uint32_t>(ctx_.batches_per_round);
  if (msg.batch_size != batch_size || msg.n_batches > round) {
    drops_.count(dds::DropReason::kOutOfRange,
                 origin + ": batch_size " + std::to_string(msg.batch_size) + ", n_batches " +
                     std::to_string(msg.n_batches) + " (this run: train.batch_size " +
                     std::to_string(batch_size) + ", at most " + std::to_string(round) +
                     " batches a round)");
    return;
  }
  const size_t waiting = pending_.waiting_of(msg.learner_id);
  const int refused =
      pending_.push({msg.request_id, msg.learner_id, msg.batch_size, msg.n_batches, 0});
  if (refused > 0) {
    drops_.count(dds::DropReason::kOverLimit,
                 origin + ": " + std::to_string(waiting) + " of its requests and " +
                     std::to_string(pending_.size()) +
                     " in all waiting (limits.max_pending_requests_per_learner " +
                     std::to_string(pending_.max_per_learner()) + ", max_pending_requests " +
                     std::to_string(pending_.max_total()) + ")");
  }
  if (pending_.waiting_of(msg.learner_id) > waiting) ++requests_;  // this one was queued
}

void ReplayService::serve() {
  bool served_any = false;
  while (!pending_.empty() && buffer_.size() > 0 &&
         batches_allowed() > batches_served_ + batches_credit_offset_) {
    PendingRequest& req = *pending_.front();
    const size_t width = ctx_.layout.row_width();
    if (batch_rows_.size() < req.batch_size * width) batch_rows_.resize(req.batch_size * width);
    if (indices_.size() < req.batch_size) indices_.resize(req.batch_size);
    buffer_.sample_indices(sample_rng_, static_cast<int>(req.batch_size), indices_.data());
    buffer_.gather(indices_.data(), static_cast<int>(req.batch_size), batch_rows_.data());
    cimarl_msg_SampleBatch msg{};
    msg.run_id = const_cast<char*>(ctx_.identity.run_id.c_str());
    msg.fingerprint = ctx_.identity.fingerprint;
    msg.request_id = req.request_id;
    msg.learner_id = req.learner_id;
    msg.batch_index = req.next_batch;
    msg.replay_size = static_cast<uint64_t>(buffer_.size());
    msg.transitions = dds::borrow_rows(ctx_.layout, batch_rows_.data(), req.batch_size);
    // A learner that does not take its batches (stopped, or gone and its lease not yet over)
    // holds each attempt up to max_blocking_time: replay says it is busy meanwhile, so that
    // launch's watchdog does not take it for hung (docs/distributed.md, Watchdog).
    bool written = false;
    for (int attempt = 0; attempt < kServeWriteAttempts && !written; ++attempt) {
      written = batches_writer_.write(msg) == dds::WriteResult::kWritten;
      if (!written) status_.set_busy(true);
    }
    if (!written) {
      // The learner that asked is gone (or stuck): its request is abandoned.
      ++dropped_requests_;
      spdlog::warn(
          "replay: sample batch for request {} of learner {} not accepted within {} s; "
          "request dropped",
          req.request_id, req.learner_id, kServeWriteAttempts);
      pending_.pop_front();
      continue;
    }
    ++batches_served_;
    samples_served_ += req.batch_size;
    served_any = true;
    if (++req.next_batch == req.n_batches) pending_.pop_front();
  }
  if (status_.message().busy) status_.set_busy(false);  // sent with the next status
  // Workers waiting for insert budget learn of it at once, not at the next heartbeat.
  if (served_any && monotonic_seconds() - last_budget_s_ > kBudgetMinPeriodS) publish_budget();
}

size_t ReplayService::poll(std::chrono::nanoseconds wait) {
  waitset_.wait(wait);
  const double status_period = ctx_.cfg.dds().status_period_ms() / 1000.0;
  size_t handled = 0;
  for (;;) {
    const size_t n = transitions_reader_.take([this](const cimarl_msg_TransitionBatch& m) {
      on_transitions(m);
    }) + requests_reader_.take([this](const cimarl_msg_SampleRequest& m) { on_request(m); });
    handled += n;
    serve();
    if (n == 0) break;
    // Transitions that never pause must not hold off the heartbeat and snapshots (run()).
    if (monotonic_seconds() - last_status_s_ >= status_period) break;
  }
  return handled;
}

void ReplayService::publish_budget() {
  cimarl_msg_InsertBudget b{};
  b.run_id = const_cast<char*>(ctx_.identity.run_id.c_str());
  b.fingerprint = ctx_.identity.fingerprint;
  b.instance_id = options_.instance_id;
  b.budget = compute_insert_budget();
  budget_writer_.write(b);  // KEEP_LAST 1: a newer one replaces it, nothing waits
  last_budget_s_ = monotonic_seconds();
}

void ReplayService::publish_status() {
  publish_budget();
  cimarl_msg_Status& s = status_.message();
  s.transitions_stored = static_cast<uint64_t>(buffer_.total_added());
  s.transition_gaps = sequences_.gaps();
  s.samples_served = samples_served_;
  s.replay_size = static_cast<uint64_t>(buffer_.size());
  s.insert_budget = compute_insert_budget();
  s.queue_depth = pending_.pending_batches();
  s.write_timeouts = batches_writer_.timeouts();
  fill_drops(drops_, s);
  status_.publish();
  last_status_s_ = monotonic_seconds();
}

std::string ReplayService::worker_report_path() const {
  return options_.run_dir + "/replay_workers.json";
}

void ReplayService::write_worker_report() {
  if (options_.run_dir.empty()) return;
  std::vector<std::pair<uint32_t, dds::WorkerSequence>> workers(sequences_.workers().begin(),
                                                                sequences_.workers().end());
  std::sort(workers.begin(), workers.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string json = "{\"time_unix_s\": " + std::to_string(realtime_seconds()) +
                     ", \"transitions_stored\": " + std::to_string(buffer_.total_added()) +
                     ", \"transitions_restored\": " + std::to_string(transitions_restored_) +
                     ", \"transition_gaps\": " + std::to_string(sequences_.gaps()) +
                     ", \"batches_served\": " + std::to_string(batches_served_) +
                     ", \"dropped\": " + std::to_string(drops_.malformed() + drops_.foreign()) +
                     ", \"workers\": [";
  for (size_t i = 0; i < workers.size(); ++i) {
    const auto& [id, w] = workers[i];
    json += std::string(i == 0 ? "" : ",") + "\n  {\"worker_id\": " + std::to_string(id) +
            ", \"batches\": " + std::to_string(w.batches) +
            ", \"transitions\": " + std::to_string(w.transitions) +
            ", \"gaps\": " + std::to_string(w.gaps) +
            ", \"repeats\": " + std::to_string(w.repeats) +
            ", \"restarts\": " + std::to_string(w.restarts) +
            ", \"next_sequence\": " + std::to_string(w.next_expected) +
            ", \"policy_version\": " + std::to_string(w.policy_version) + "}";
  }
  json += "]}\n";
  make_dirs(options_.run_dir);
  write_file_atomic(worker_report_path(), json);
  last_worker_report_s_ = monotonic_seconds();
}

void ReplayService::run(const std::atomic<bool>& stop) {
  const double status_period = ctx_.cfg.dds().status_period_ms() / 1000.0;
  const int snapshot_period = ctx_.cfg.replay().snapshot_period_s();
  publish_status();
  while (!stop.load()) {
    poll(std::chrono::milliseconds(20));
    if (monotonic_seconds() - last_status_s_ >= status_period) publish_status();
    if (monotonic_seconds() - last_worker_report_s_ >= kWorkerReportPeriodS) {
      write_worker_report();
    }
    if (snapshot_period > 0 && monotonic_seconds() - last_snapshot_s_ >= snapshot_period) {
      snapshot();
    }
  }
  // What arrived before the stop is stored too (workers are stopped first); poll returns
  // early when a status is due, hence the loop.
  while (poll(std::chrono::milliseconds(0)) > 0) publish_status();
  snapshot();
  publish_status();
  write_worker_report();
  spdlog::info("replay: stopped with {} transitions stored, {} gaps, {} batches served",
               buffer_.total_added(), sequences_.gaps(), batches_served_);
}

ReplayCounters ReplayService::counters() const {
  ReplayCounters c;
  c.transitions_stored = static_cast<uint64_t>(buffer_.total_added());
  c.transitions_restored = transitions_restored_;
  c.transition_gaps = sequences_.gaps();
  c.repeats = sequences_.repeats();
  c.worker_restarts = sequences_.restarts();
  c.batches_served = batches_served_;
  c.samples_served = samples_served_;
  c.requests = requests_;
  c.size = static_cast<uint64_t>(buffer_.size());
  c.insert_budget = compute_insert_budget();
  c.snapshots = snapshots_;
  c.pending_requests = pending_.size();
  c.request_learners = pending_.learners();
  c.tracked_workers = sequences_.size();
  return c;
}

}  // namespace cimarl
