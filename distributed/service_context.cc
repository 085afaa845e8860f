#include "distributed/service_context.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <stdexcept>

#include "common/algorithm_info.h"
#include "common/dds/dds_log.h"
#include "common/dds/error.h"
#include "common/files.h"
#include "replay/rate_limiter.h"
#include "sim/env.h"

namespace cimarl {

ServiceContext make_service_context(const config::ExperimentConfig& cfg) {
  if (cfg.dds().run_id().empty()) {
    throw std::invalid_argument("dds.run_id is empty: every role of a run needs the same run id");
  }
  if (cfg.dds().transitions_per_message() < 1 || cfg.dds().transitions_per_message() > 100000) {
    throw std::invalid_argument("dds.transitions_per_message must be in 1..100000, got " +
                                std::to_string(cfg.dds().transitions_per_message()));
  }
  if (cfg.dds().status_period_ms() < 1) {
    throw std::invalid_argument("dds.status_period_ms must be >= 1, got " +
                                std::to_string(cfg.dds().status_period_ms()));
  }
  if (cfg.replay().samples_per_insert() < 0 || cfg.replay().prefetch_batches() < 0 ||
      cfg.replay().max_unserved_rounds() < 0 || cfg.replay().snapshot_period_s() < 0) {
    throw std::invalid_argument(
        "replay.samples_per_insert, prefetch_batches, max_unserved_rounds and "
        "snapshot_period_s must be >= 0");
  }
  ServiceContext ctx;
  ctx.cfg = cfg;
  // Shapes and metric names only: no role but the worker builds a world.
  const sim::EnvSpec spec = sim::scenario_spec(cfg);
  ctx.layout = TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim};
  ctx.experiment = dds::ExperimentDescription{cfg.scenario(), static_cast<uint32_t>(spec.n_agents),
                                              static_cast<uint32_t>(spec.obs_dim),
                                              static_cast<uint32_t>(spec.act_dim), cfg.algorithm()};
  ctx.experiment_text = dds::describe_experiment(ctx.experiment);
  ctx.identity = dds::make_run_identity(cfg.dds().run_id(), ctx.experiment);
  ctx.episode_length = spec.episode_length;
  ctx.metric_names = spec.metric_names;
  ctx.batches_per_round = batches_per_round(cfg, ctx.layout) * cfg.train().updates_per_round();
  ctx.warmup = RateLimiter::warmup_of(cfg.train(), spec.episode_length);
  return ctx;
}

std::string generate_run_id(const config::ExperimentConfig& cfg) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&now));
  char random[24];
  std::snprintf(random, sizeof(random), "%016llx", static_cast<unsigned long long>(random_u64()));
  return cfg.algorithm() + "-" + stamp + "-" + std::to_string(::getpid()) + "-" + random;
}

dds::EndpointOptions reader_options(const config::ExperimentConfig& cfg, dds::TopicKind kind) {
  const config::LimitsConfig& l = cfg.limits();
  dds::EndpointOptions o;
  switch (kind) {
    case dds::TopicKind::kTransitions:
      o.reader_max_samples = l.transitions_reader_samples();
      break;
    case dds::TopicKind::kSampleRequests:
      o.reader_max_samples = l.requests_reader_samples();
      break;
    case dds::TopicKind::kSampleBatches:
      o.reader_max_samples = l.batches_reader_samples();
      break;
    case dds::TopicKind::kStatus:
    case dds::TopicKind::kWorkerProgress:  // one instance per worker process
      o.reader_max_instances = l.status_reader_instances();
      break;
    case dds::TopicKind::kPolicyWeights:
    case dds::TopicKind::kInsertBudget:
      break;
  }
  return o;
}

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool accept_status(const ServiceContext& ctx, const cimarl_msg_Status& msg,
                   dds::DropCounter& drops) {
  const dds::DropReason reason =
      dds::validate(msg, ctx.identity, static_cast<uint32_t>(ctx.metric_names.size()));
  if (reason == dds::DropReason::kNone) return true;
  drops.count(reason,
              std::string("topic cimarl/status, role ") + (msg.role != nullptr ? msg.role : "?"));
  return false;
}

void fill_drops(const dds::DropCounter& drops, cimarl_msg_Status& status) {
  for (const StatusDropField& f : kStatusDropFields) status.*f.count = drops.count_of(f.reason);
}

uint64_t total_drops(const cimarl_msg_Status& status) {
  uint64_t n = 0;
  for (const StatusDropField& f : kStatusDropFields) n += status.*f.count;
  return n;
}

StatusPublisher::StatusPublisher(const ServiceContext& ctx, const dds::Participant& participant,
                                 std::string role, uint64_t instance_id)
    : writer_(participant),
      run_id_(ctx.identity.run_id),
      experiment_text_(ctx.experiment_text),
      role_(std::move(role)) {
  msg_.run_id = const_cast<char*>(run_id_.c_str());
  msg_.experiment = const_cast<char*>(experiment_text_.c_str());
  msg_.role = const_cast<char*>(role_.c_str());
  msg_.fingerprint = ctx.identity.fingerprint;
  msg_.instance_id = instance_id;
  msg_.process_id = ::getpid();
}

void StatusPublisher::publish() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  msg_.timestamp_ns = static_cast<int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
  dds::flush_dds_log();
  const dds::DdsLogCounts log = dds::dds_log_counts();
  msg_.security_handshakes_refused = log.handshakes_refused;
  msg_.security_permissions_refused = log.permissions_refused;
  // KEEP_LAST: never blocks for long; a timeout only means a slow reader, try next time.
  writer_.write(msg_);
  last_publish_s_ = monotonic_seconds();
}

void StatusPublisher::set_busy(bool busy) {
  msg_.busy = busy;
  // Cleared with the role's next status, which carries fresh counters (a busy=false status
  // now would carry those from before a restore).
  if (busy) publish();
}

bool StatusPublisher::publish_every(double period_s) {
  if (monotonic_seconds() - last_publish_s_ < period_s) return false;
  publish();
  return true;
}

ReaderWaitSet::ReaderWaitSet(const dds::Participant& participant) {
  waitset_ = dds::check_entity(dds_create_waitset(participant.handle()), "creating a waitset");
}

ReaderWaitSet::~ReaderWaitSet() {
  for (const dds_entity_t c : conditions_) dds_delete(c);
  dds_delete(waitset_);
}

void ReaderWaitSet::attach(const dds::ReaderBase& reader) {
  const dds_entity_t condition = dds::check_entity(
      dds_create_readcondition(reader.handle(), DDS_ANY_STATE), "creating a read condition");
  conditions_.push_back(condition);
  dds::check_return(dds_waitset_attach(waitset_, condition, condition),
                    "attaching a read condition to a waitset");
}

bool ReaderWaitSet::wait(std::chrono::nanoseconds timeout) {
  const dds_return_t n = dds::check_return(
      dds_waitset_wait(waitset_, nullptr, 0, static_cast<dds_duration_t>(timeout.count())),
      "waiting on readers");
  return n > 0;
}

uint32_t total_matched_writers(const dds::ReaderBase& reader) {
  dds_subscription_matched_status_t status{};
  dds::check_return(dds_get_subscription_matched_status(reader.handle(), &status),
                    "reading the subscription-matched status");
  return status.total_count;
}

LagSummary summarize_lags(std::vector<uint64_t> lags) {
  LagSummary s;
  if (lags.empty()) return s;
  std::sort(lags.begin(), lags.end());
  s.p50 = lags[lags.size() / 2];
  s.p90 = lags[std::min(lags.size() - 1, lags.size() * 9 / 10)];
  s.max = lags.back();
  return s;
}

}  // namespace cimarl
