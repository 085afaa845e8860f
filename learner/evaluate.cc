#include "learner/evaluate.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "actor/rollout.h"

namespace cimarl {
namespace {

constexpr uint64_t kEvalStreamBase = 1ull << 48;  // far from every training stream

int metric_index(const sim::EnvSpec& spec, const std::string& name) {
  const auto it = std::find(spec.metric_names.begin(), spec.metric_names.end(), name);
  if (it == spec.metric_names.end()) {
    throw std::invalid_argument("scenario '" + spec.scenario + "' reports no metric '" + name +
                                "'");
  }
  return static_cast<int>(it - spec.metric_names.begin());
}

void mean_std(const std::vector<double>& v, double* mean, double* std) {
  double s = 0;
  for (double x : v) s += x;
  *mean = v.empty() ? 0 : s / v.size();
  double s2 = 0;
  for (double x : v) s2 += (x - *mean) * (x - *mean);
  *std = v.empty() ? 0 : std::sqrt(s2 / v.size());
}

}  // namespace

EvalResult evaluate(const config::ExperimentConfig& cfg, const nn::Params& policy_block,
                    int episodes, uint64_t seed) {
  if (episodes <= 0) throw std::invalid_argument("--episodes must be > 0");
  sim::EnvOptions eo = sim::env_options(cfg);
  eo.threads = 1;
  eo.num_envs = std::min(episodes, 100);
  eo.seed = seed;
  eo.stream_base = kEvalStreamBase;
  auto env = sim::make_env(eo);
  const sim::EnvSpec spec = env->spec();
  const int coverage = metric_index(spec, "coverage"), distance = metric_index(spec, "distance");
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, cfg.network().hidden(),
                 cfg.network().layers()};
  ps.action_mode = action_mode_for(cfg.algorithm());  // maac: one-hot argmax when evaluating
  RolloutWorker worker(std::move(env), ps, cfg.train().gumbel_temperature(),
                       Rng::derive(seed, kEvalStreamBase - 1));
  worker.set_policy(policy_block, 0);
  std::vector<float> rows(static_cast<size_t>(worker.num_envs()) * worker.layout().row_width());
  std::vector<double> cov, dist, ret;
  while (static_cast<int>(cov.size()) < episodes) {
    worker.step(rows.data(), /*exploring=*/false);
    for (const auto& ep : worker.finished()) {
      if (static_cast<int>(cov.size()) == episodes) break;
      cov.push_back(ep.metrics[coverage]);
      dist.push_back(ep.metrics[distance]);
      ret.push_back(ep.episode_return);
    }
  }
  EvalResult r;
  r.scenario = cfg.scenario();
  r.algorithm = cfg.algorithm();
  r.episodes = episodes;
  mean_std(cov, &r.coverage_mean, &r.coverage_std);
  mean_std(dist, &r.distance_mean, &r.distance_std);
  double unused;
  mean_std(ret, &r.return_mean, &unused);
  return r;
}

std::string to_json(const EvalResult& r) {
  std::ostringstream os;
  os.precision(6);
  os << "{\"scenario\": \"" << r.scenario << "\", \"algorithm\": \"" << r.algorithm
     << "\", \"episodes\": " << r.episodes << ", \"coverage_mean\": " << r.coverage_mean
     << ", \"coverage_std\": " << r.coverage_std << ", \"distance_mean\": " << r.distance_mean
     << ", \"distance_std\": " << r.distance_std << ", \"return_mean\": " << r.return_mean << "}";
  return os.str();
}

}  // namespace cimarl
