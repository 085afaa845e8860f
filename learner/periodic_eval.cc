#include "learner/periodic_eval.h"

#include <utility>

#include <spdlog/spdlog.h>

#include "common/random.h"
#include "common/random_streams.h"
#include "learner/evaluate.h"

namespace cimarl {

PeriodicEval::PeriodicEval(const config::ExperimentConfig& cfg,
                           const std::vector<std::string>& metric_names, sim::MakeEnvFn make_env)
    : cfg_(cfg), make_env_(std::move(make_env)), columns_per_schedule_(metric_names.size() + 2) {
  const auto& t = cfg.train();
  add_schedule("eval/", t.eval_every_episodes(), t.eval_during_episodes(), seed_of(cfg),
               metric_names);
  const uint64_t seed2 = t.eval2_seed() >= 0 ? static_cast<uint64_t>(t.eval2_seed()) : seed_of(cfg);
  add_schedule("eval2/", t.eval2_every_episodes(), t.eval2_episodes(), seed2, metric_names);
}

void PeriodicEval::add_schedule(const std::string& prefix, int64_t every, int episodes,
                                uint64_t seed, const std::vector<std::string>& metric_names) {
  if (every <= 0) return;
  schedules_.push_back({every, every, episodes, seed, columns_.size(), false});
  columns_.push_back({prefix + "episode", 0.0});
  for (const auto& name : metric_names) columns_.push_back({prefix + name, 0.0});
  columns_.push_back({prefix + "return", 0.0});
}

uint64_t PeriodicEval::seed_of(const config::ExperimentConfig& cfg) {
  return Rng::derive(cfg.seed(), streams::kPeriodicEval).next_u64();
}

void PeriodicEval::resume_at(int64_t episodes) {
  for (Schedule& s : schedules_) s.next = (episodes / s.every + 1) * s.every;
}

bool PeriodicEval::maybe_run(int64_t episodes, const nn::Params& policy_block) {
  bool ran = false;
  for (Schedule& s : schedules_) {
    if (episodes < s.next) continue;
    const EvalResult r = evaluate(cfg_, policy_block, s.episodes, s.seed, make_env_);
    size_t k = s.first_column;
    columns_[k++].value = static_cast<double>(episodes);
    for (const MetricStat& m : r.metrics) columns_[k++].value = m.mean;
    columns_[k].value = r.return_mean;
    spdlog::info("episode {}: evaluation over {} episodes: {}", episodes, r.episodes,
                 describe_metrics(r));
    while (s.next <= episodes) s.next += s.every;
    s.fresh = ran = true;
  }
  return ran;
}

std::vector<Metric> PeriodicEval::take_fresh() {
  std::vector<Metric> out;
  for (Schedule& s : schedules_) {
    if (!s.fresh) continue;
    const auto first = columns_.begin() + static_cast<std::ptrdiff_t>(s.first_column);
    out.insert(out.end(), first, first + static_cast<std::ptrdiff_t>(columns_per_schedule_));
    s.fresh = false;
  }
  return out;
}

}  // namespace cimarl
