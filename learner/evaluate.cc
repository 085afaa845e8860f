#include "learner/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "actor/rollout.h"

namespace cimarl {
namespace {

constexpr int kNotCounted = -1;
// Metrics that to_json also reports under their bare name (the mean): the TurtleBot3 rates,
// by the names docs/spec/tasks.md gives them.
constexpr const char* kBareMetrics[] = {"success_rate", "collision_rate"};

void mean_std(const std::vector<double>& v, double* mean, double* std) {
  double s = 0;
  for (double x : v) s += x;
  *mean = v.empty() ? 0 : s / v.size();
  double s2 = 0;
  for (double x : v) s2 += (x - *mean) * (x - *mean);
  *std = v.empty() ? 0 : std::sqrt(s2 / v.size());
}

}  // namespace

const MetricStat* EvalResult::metric(const std::string& name) const {
  for (const MetricStat& m : metrics) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

EvalResult evaluate(const config::ExperimentConfig& cfg, const nn::Params& policy_block,
                    int episodes, uint64_t seed, const sim::MakeEnvFn& make_env,
                    const sim::ControllerFn& controller, const std::string& controller_name) {
  if (episodes <= 0) throw std::invalid_argument("--episodes must be > 0");
  sim::EnvOptions eo = sim::env_options(cfg);
  eo.threads = 1;
  eo.num_envs = std::min(episodes, 100);
  eo.seed = seed;
  eo.stream_base = kEvalStreamBase;
  auto env = make_env ? make_env(eo) : sim::make_env(eo);
  const sim::EnvSpec spec = env->spec();
  const size_t n_metrics = spec.metric_names.size();
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, cfg.network().hidden(),
                 cfg.network().layers()};
  ps.action_mode = action_mode_for(cfg.algorithm());  // maac: one-hot argmax when evaluating
  RolloutWorker worker(std::move(env), ps, cfg.train().gumbel_temperature(),
                       Rng::derive(seed, kEvalStreamBase - 1));
  worker.set_policy(policy_block, 0);
  worker.set_controller(controller);
  const int m = worker.num_envs();
  std::vector<float> rows(static_cast<size_t>(m) * worker.layout().row_width());
  // Episodes are numbered in the order they start: all envs start at step 0 (envs in
  // order), then each env that ends one starts the next, in env order within a step.
  // Only the first `episodes` numbers are kept; results go to their number's slot.
  std::vector<int> slot_of_env(static_cast<size_t>(m));
  int started = 0;
  for (int e = 0; e < m; ++e) slot_of_env[e] = started < episodes ? started++ : kNotCounted;
  std::vector<double> ret(static_cast<size_t>(episodes));
  std::vector<double> metric(static_cast<size_t>(episodes) * n_metrics);  // [slot][metric]
  int done = 0;
  while (done < episodes) {
    worker.step(rows.data(), /*exploring=*/false);
    for (const auto& ep : worker.finished()) {
      int& slot = slot_of_env[static_cast<size_t>(ep.env)];
      if (slot != kNotCounted) {
        ret[slot] = ep.episode_return;
        std::copy(ep.metrics.begin(), ep.metrics.end(), metric.begin() + slot * n_metrics);
        ++done;
      }
      slot = started < episodes ? started++ : kNotCounted;  // the episode it starts now
    }
  }
  EvalResult r;
  r.scenario = cfg.scenario();
  r.algorithm = controller ? "controller:" + controller_name : cfg.algorithm();
  r.episodes = episodes;
  std::vector<double> values(static_cast<size_t>(episodes));
  for (size_t k = 0; k < n_metrics; ++k) {
    for (int i = 0; i < episodes; ++i) values[i] = metric[i * n_metrics + k];
    MetricStat stat{spec.metric_names[k]};
    mean_std(values, &stat.mean, &stat.std);
    r.metrics.push_back(stat);
  }
  if (const MetricStat* c = r.metric("coverage")) {
    r.coverage_mean = c->mean, r.coverage_std = c->std;
  }
  if (const MetricStat* d = r.metric("distance")) {
    r.distance_mean = d->mean, r.distance_std = d->std;
  }
  double unused;
  mean_std(ret, &r.return_mean, &unused);
  return r;
}

std::string to_json(const EvalResult& r) {
  std::ostringstream os;
  os.precision(6);
  std::vector<std::string> non_finite;
  // JSON has no inf or nan: such a value is written null and its key listed in "non_finite".
  auto number = [&](const std::string& key, double v) {
    os << ", \"" << key << "\": ";
    if (std::isfinite(v)) {
      os << v;
    } else {
      os << "null";
      non_finite.push_back(key);
    }
  };
  os << "{\"scenario\": \"" << r.scenario << "\", \"algorithm\": \"" << r.algorithm
     << "\", \"episodes\": " << r.episodes;
  for (const MetricStat& m : r.metrics) {
    number(m.name + "_mean", m.mean);
    number(m.name + "_std", m.std);
  }
  for (const char* bare : kBareMetrics) {
    if (const MetricStat* m = r.metric(bare)) number(bare, m->mean);
  }
  number("return_mean", r.return_mean);
  if (!non_finite.empty()) {
    os << ", \"non_finite\": [";
    for (size_t i = 0; i < non_finite.size(); ++i) {
      os << (i ? ", \"" : "\"") << non_finite[i] << "\"";
    }
    os << "], \"note\": \"the values listed in non_finite were inf or nan (the policy's "
          "outputs or the episodes' metrics are not finite); written as null\"";
  }
  os << "}";
  return os.str();
}

std::string describe_metrics(const EvalResult& r) {
  std::string out;
  char buf[128];
  for (const MetricStat& m : r.metrics) {
    std::snprintf(buf, sizeof(buf), "%.3f +- %.3f, ", m.mean, m.std);
    out += m.name + " " + buf;
  }
  std::snprintf(buf, sizeof(buf), "return %.3f", r.return_mean);
  return out + buf;
}

}  // namespace cimarl
