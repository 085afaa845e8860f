#include "cli/render/episode_trace.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "learner/evaluate.h"
#include "nn/policy.h"

namespace cimarl::render {
namespace {

constexpr int kMaxEnvs = 100;  // episodes stepped together (each env runs one)

void append_positions(const sim::SceneFrame& frame, EpisodeTrace& trace) {
  trace.paths.resize(frame.agents.size());
  for (size_t a = 0; a < frame.agents.size(); ++a) {
    trace.paths[a].push_back(frame.agents[a].position);
  }
}

// Episodes [first, first + count), one per env of one batch.
void record_batch(const config::ExperimentConfig& cfg, const nn::Params& policy_block, int first,
                  int count, uint64_t seed, const sim::MakeEnvFn& make_env,
                  std::vector<EpisodeTrace>& out) {
  sim::EnvOptions eo = sim::env_options(cfg);
  eo.threads = 1;
  eo.num_envs = count;
  eo.seed = seed;
  eo.stream_base = kEvalStreamBase + static_cast<uint64_t>(first);
  auto env = make_env ? make_env(eo) : sim::make_env(eo);
  const sim::EnvSpec& spec = env->spec();
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, cfg.network().hidden(),
                 cfg.network().layers()};
  ps.action_mode = action_mode_for(cfg.algorithm());
  PolicySet policy(ps, count);
  if (policy_block.size() != policy.block().size()) {
    throw std::invalid_argument("policy block of " + std::to_string(policy_block.size()) +
                                " floats, the scenario's actors have " +
                                std::to_string(policy.block().size()));
  }
  std::copy(policy_block.begin(), policy_block.end(), policy.block().begin());
  Rng rng = Rng::derive(seed, kEvalStreamBase - 1);  // unused without exploration

  env->reset_all();
  const size_t base = out.size();
  for (int e = 0; e < count; ++e) {
    EpisodeTrace t;
    t.scenario = cfg.scenario();
    t.algorithm = cfg.algorithm();
    t.episode = first + e;
    t.metric_names = spec.metric_names;
    if (!env->scene(e, &t.first)) {
      throw std::invalid_argument("scenario '" + spec.scenario + "' cannot be drawn (its env " +
                                  "describes no scene)");
    }
    append_positions(t.first, t);
    out.push_back(std::move(t));
  }
  const int n = spec.n_agents, m = count;
  const size_t n_metrics = spec.metric_names.size();
  std::vector<float> actions(static_cast<size_t>(n) * m * spec.act_dim);
  std::vector<uint8_t> finished(static_cast<size_t>(m), 0);
  sim::SceneFrame frame;
  int running = m;
  while (running > 0) {
    policy.act(env->observations(), m, /*explore=*/false, cfg.train().gumbel_temperature(), rng,
               actions.data());
    env->step(actions.data());  // finished envs stay finished (no reset_done)
    const float* rewards = env->rewards();
    const uint8_t* done = env->episode_done();
    for (int e = 0; e < m; ++e) {
      if (finished[static_cast<size_t>(e)]) continue;
      EpisodeTrace& t = out[base + static_cast<size_t>(e)];
      double mean_reward = 0;
      for (int j = 0; j < n; ++j) mean_reward += rewards[static_cast<size_t>(j) * m + e];
      t.episode_return += mean_reward / n;
      ++t.steps;
      env->scene(e, &frame);
      append_positions(frame, t);
      if (done[e]) {
        t.last = frame;
        const double* metrics = env->metrics() + static_cast<size_t>(e) * n_metrics;
        t.metrics.assign(metrics, metrics + n_metrics);
        finished[static_cast<size_t>(e)] = 1;
        --running;
      }
    }
  }
}

}  // namespace

std::vector<EpisodeTrace> record_episodes(const config::ExperimentConfig& cfg,
                                          const nn::Params& policy_block, int episodes,
                                          uint64_t seed, const sim::MakeEnvFn& make_env) {
  if (episodes < 1) {
    throw std::invalid_argument("--episodes must be >= 1, got " + std::to_string(episodes));
  }
  std::vector<EpisodeTrace> traces;
  traces.reserve(static_cast<size_t>(episodes));
  for (int first = 0; first < episodes; first += kMaxEnvs) {
    record_batch(cfg, policy_block, first, std::min(kMaxEnvs, episodes - first), seed, make_env,
                 traces);
  }
  return traces;
}

}  // namespace cimarl::render
