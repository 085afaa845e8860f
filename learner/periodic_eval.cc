#include "learner/periodic_eval.h"

#include <utility>

#include <spdlog/spdlog.h>

#include "common/random.h"
#include "common/random_streams.h"
#include "learner/evaluate.h"

namespace cimarl {
namespace {}  // namespace

PeriodicEval::PeriodicEval(const config::ExperimentConfig& cfg,
                           const std::vector<std::string>& metric_names, sim::MakeEnvFn make_env)
    : cfg_(cfg),
      make_env_(std::move(make_env)),
      every_(cfg.train().eval_every_episodes()),
      next_(every_) {
  if (every_ <= 0) return;
  columns_.push_back({"eval/episode", 0.0});
  for (const auto& name : metric_names) columns_.push_back({"eval/" + name, 0.0});
  columns_.push_back({"eval/return", 0.0});
}

uint64_t PeriodicEval::seed_of(const config::ExperimentConfig& cfg) {
  return Rng::derive(cfg.seed(), streams::kPeriodicEval).next_u64();
}

void PeriodicEval::resume_at(int64_t episodes) {
  if (every_ > 0) next_ = (episodes / every_ + 1) * every_;
}

bool PeriodicEval::maybe_run(int64_t episodes, const nn::Params& policy_block) {
  if (every_ <= 0 || episodes < next_) return false;
  const EvalResult r =
      evaluate(cfg_, policy_block, cfg_.train().eval_during_episodes(), seed_of(cfg_), make_env_);
  size_t k = 0;
  columns_[k++].value = static_cast<double>(episodes);
  for (const MetricStat& m : r.metrics) columns_[k++].value = m.mean;
  columns_[k].value = r.return_mean;
  spdlog::info("episode {}: evaluation over {} episodes: {}", episodes, r.episodes,
               describe_metrics(r));
  while (next_ <= episodes) next_ += every_;
  return true;
}

}  // namespace cimarl
