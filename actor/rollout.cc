#include "actor/rollout.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cimarl {

RolloutWorker::RolloutWorker(std::unique_ptr<sim::VectorEnv> env, const PolicyShape& policy_shape,
                             float temperature, Rng rng, int threads)
    : env_(std::move(env)), temperature_(temperature), rng_(rng) {
  if (threads < 1) {
    throw std::invalid_argument("RolloutWorker threads must be at least 1, got " +
                                std::to_string(threads));
  }
  const sim::EnvSpec& spec = env_->spec();
  if (policy_shape.n_agents != spec.n_agents || policy_shape.obs_dim != spec.obs_dim ||
      policy_shape.act_dim != spec.act_dim) {
    throw std::invalid_argument("policy shape does not match scenario '" + spec.scenario + "'");
  }
  layout_ = TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim};
  policy_ = PolicySet(policy_shape, env_->num_envs(), threads);
  if (threads > 1) pool_ = std::make_unique<ThreadPool>(threads);
  actions_.resize(static_cast<size_t>(spec.n_agents) * env_->num_envs() * spec.act_dim);
  returns_.assign(env_->num_envs(), 0.0);
  env_episodes_.assign(env_->num_envs(), 0);
  episode_steps_.assign(env_->num_envs(), 0);
  rng_words_ = static_cast<size_t>(env_->rng_words_per_env());
  episode_start_rng_ = env_->rng_state();
  env_->reset_all();
}

void RolloutWorker::set_policy(const nn::Params& block, uint64_t version) {
  if (block.size() != policy_.block().size()) {
    throw std::invalid_argument("policy block of " + std::to_string(block.size()) +
                                " floats, the worker's actors have " +
                                std::to_string(policy_.block().size()));
  }
  std::copy(block.begin(), block.end(), policy_.block().begin());
  policy_.set_version(version);
}

void RolloutWorker::check_actions() const {
  bool bad = false;
  for (const float x : actions_) bad |= !std::isfinite(x);
  if (!bad) return;
  const int m = env_->num_envs(), a = layout_.act_dim;
  const auto first =
      std::find_if(actions_.begin(), actions_.end(), [](float x) { return !std::isfinite(x); });
  const size_t at = static_cast<size_t>(first - actions_.begin()) / a;  // agent-major: j * m + e
  const size_t agent = at / m, env = at % m;
  throw NonFiniteActions(
      (controller_ ? std::string("the controller of agent ") : std::string("the actor of agent ")) +
      std::to_string(agent) + " gave a non-finite action (" + std::to_string(*first) + ") in env " +
      std::to_string(env) + " with policy version " + std::to_string(policy_.version()) +
      ": its weights overflow the forward pass (blown up by the learner's steps: a learning "
      "rate far too large?); acting on stops here, nothing could learn from it");
}

bool RolloutWorker::at_episode_boundary() const {
  const int32_t* steps = env_->episode_step();
  for (int e = 0; e < env_->num_envs(); ++e) {
    if (steps[e] != 0) return false;
  }
  return true;
}

void RolloutWorker::step(float* rows, bool exploring) {
  const int m = env_->num_envs();
  const int n = layout_.n_agents, o = layout_.obs_dim, a = layout_.act_dim;
  const int w = layout_.row_width();
  const float* obs = env_->observations();
  if (controller_) {
    controller_(obs, m, actions_.data());
  } else {
    policy_.act(obs, m, exploring, temperature_, rng_, actions_.data(), pool_.get());
  }
  check_actions();
  // An agent whose own episode was over before this step is frozen in it.
  const uint8_t* was_done = env_->agent_done();
  for (int e = 0; e < m; ++e) {
    float* row = rows + static_cast<size_t>(e) * w;
    for (int j = 0; j < n; ++j) {
      const size_t k = static_cast<size_t>(j) * m + e;
      std::copy_n(obs + k * o, o, row + layout_.obs_offset(j));
      std::copy_n(actions_.data() + k * a, a, row + layout_.act_offset(j));
      row[layout_.frozen_offset(j)] = was_done != nullptr && was_done[k] ? 1.0f : 0.0f;
    }
  }
  env_->step(actions_.data());
  const float* next = env_->observations();
  const float* rew = env_->rewards();
  const uint8_t* term = env_->terminal();
  const uint8_t* done = env_->episode_done();
  const uint8_t* agent_done = env_->agent_done();
  const double* metrics = env_->metrics();
  const int n_metrics = static_cast<int>(env_->spec().metric_names.size());
  finished_.clear();
  for (int e = 0; e < m; ++e) {
    float* row = rows + static_cast<size_t>(e) * w;
    double mean_reward = 0;
    for (int j = 0; j < n; ++j) {
      const float r = rew[static_cast<size_t>(j) * m + e];
      row[layout_.reward_offset(j)] = r;
      mean_reward += r;
      std::copy_n(next + (static_cast<size_t>(j) * m + e) * o, o, row + layout_.next_obs_offset(j));
      row[layout_.done_offset(j)] =
          agent_done != nullptr && agent_done[static_cast<size_t>(j) * m + e] ? 1.0f : 0.0f;
    }
    row[layout_.terminal_offset()] = term[e] ? 1.0f : 0.0f;
    returns_[e] += mean_reward / n;
    ++episode_steps_[e];
    if (done[e]) {
      EpisodeResult r;
      r.episode_return = returns_[e];
      r.metrics.assign(metrics + static_cast<size_t>(e) * n_metrics,
                       metrics + static_cast<size_t>(e + 1) * n_metrics);
      r.env = e;
      r.env_episode = env_episodes_[e]++;
      r.steps = episode_steps_[e];
      finished_.push_back(std::move(r));
      returns_[e] = 0;
      episode_steps_[e] = 0;
      // reset_done() below draws the next episode from this state.
      if (rng_words_ > 0) {
        env_->get_env_rng(e, &episode_start_rng_[static_cast<size_t>(e) * rng_words_]);
      }
    }
  }
  env_->reset_done();
}

RolloutResumeState RolloutWorker::resume_state() const {
  return RolloutResumeState{episode_start_rng_, env_episodes_};
}

void RolloutWorker::resume(const RolloutResumeState& state) {
  const size_t m = static_cast<size_t>(env_->num_envs());
  if (!state.env_episodes.empty() && state.env_episodes.size() != m) {
    throw std::invalid_argument("resume state has episode counts of " +
                                std::to_string(state.env_episodes.size()) +
                                " envs, the worker has " + std::to_string(m));
  }
  env_->set_rng_state(state.env_rng);  // throws when the size does not fit
  episode_start_rng_ = state.env_rng;
  env_->reset_all();
  std::fill(returns_.begin(), returns_.end(), 0.0);
  std::fill(episode_steps_.begin(), episode_steps_.end(), 0);
  if (state.env_episodes.empty()) {
    std::fill(env_episodes_.begin(), env_episodes_.end(), 0);
  } else {
    env_episodes_ = state.env_episodes;
  }
}

}  // namespace cimarl
