#include "sim/particle/particle_env.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace cimarl::sim::particle {

namespace {

std::unique_ptr<const Scenario> checked(std::unique_ptr<const Scenario> scenario,
                                        const EnvOptions& options) {
  if (!scenario) throw std::invalid_argument("ParticleEnv: no scenario");
  check_batch_options(options);
  return scenario;
}

}  // namespace

struct ParticleEnv::StepTask {
  ParticleEnv* env;
  const float* actions_f32;
  const double* actions_f64;

  static void run(void* context, int slice) {
    auto* task = static_cast<StepTask*>(context);
    const int begin = task->env->slice_begin_[slice];
    const int end = task->env->slice_begin_[slice + 1];
    if (task->actions_f64 != nullptr) {
      task->env->step_slice(task->actions_f64, begin, end);
    } else {
      task->env->step_slice(task->actions_f32, begin, end);
    }
  }
};

ParticleEnv::ParticleEnv(std::unique_ptr<const Scenario> scenario, const EnvOptions& options)
    : scenario_(checked(std::move(scenario), options)),
      physics_(scenario_->physics()),
      state_(options.num_envs, scenario_->layout().n_agents, scenario_->layout().n_landmarks),
      pool_(std::min(options.threads, options.num_envs)) {
  const ScenarioLayout& layout = scenario_->layout();
  spec_.scenario = layout.name;
  spec_.n_agents = layout.n_agents;
  spec_.obs_dim = layout.obs_dim;
  spec_.act_dim = kActionDim;
  spec_.episode_length = layout.episode_length;
  spec_.metric_names = layout.metric_names;

  const size_t m = static_cast<size_t>(options.num_envs);
  const size_t n = static_cast<size_t>(layout.n_agents);
  rngs_.reserve(m);
  for (size_t e = 0; e < m; ++e) {
    rngs_.push_back(Rng::derive(options.seed, options.stream_base + e));
  }
  force_x_.assign(n * m, 0.0);
  force_y_.assign(n * m, 0.0);
  observations_.assign(n * m * static_cast<size_t>(layout.obs_dim), 0.0f);
  rewards_f64_.assign(n * m, 0.0);
  rewards_.assign(n * m, 0.0f);
  terminal_.assign(m, 0);
  episode_done_.assign(m, 0);
  metrics_.assign(m * layout.metric_names.size(), 0.0);
  episode_step_.assign(m, 0);
  slice_begin_ = pool_.slice_bounds(options.num_envs);
  reset_all();
}

void ParticleEnv::reset_env(int env) {
  scenario_->reset(state_, env, rngs_[static_cast<size_t>(env)]);
  scenario_->observe(state_, env, env + 1, observations_.data());
  episode_step_[static_cast<size_t>(env)] = 0;
  episode_done_[static_cast<size_t>(env)] = 0;
  terminal_[static_cast<size_t>(env)] = 0;
}

void ParticleEnv::reset_all() {
  for (int e = 0; e < num_envs(); ++e) reset_env(e);
}

void ParticleEnv::reset_done() {
  for (int e = 0; e < num_envs(); ++e) {
    if (episode_done_[static_cast<size_t>(e)]) reset_env(e);
  }
}

void ParticleEnv::step(const float* actions) { step_slices(actions); }

void ParticleEnv::step_f64(const double* actions) { step_slices(actions); }

template <typename Action>
void ParticleEnv::step_slices(const Action* actions) {
  StepTask task{this, nullptr, nullptr};
  if constexpr (std::is_same_v<Action, double>) {
    task.actions_f64 = actions;
  } else {
    task.actions_f32 = actions;
  }
  pool_.run(pool_.threads(), [&task](int slice) { StepTask::run(&task, slice); });
}

template <typename Action>
void ParticleEnv::step_slice(const Action* actions, int begin, int end) {
  if (begin >= end) return;
  set_action_forces(physics_, state_, actions, begin, end, force_x_.data(), force_y_.data());
  step_physics(physics_, state_, begin, end, force_x_.data(), force_y_.data());
  scenario_->observe(state_, begin, end, observations_.data());
  scenario_->reward(state_, begin, end, rewards_f64_.data());
  const size_t m = static_cast<size_t>(num_envs());
  for (int a = 0; a < spec_.n_agents; ++a) {
    const size_t row = static_cast<size_t>(a) * m;
    for (size_t e = static_cast<size_t>(begin); e < static_cast<size_t>(end); ++e) {
      rewards_[row + e] = static_cast<float>(rewards_f64_[row + e]);
    }
  }
  const int length = spec_.episode_length;
  const size_t n_metrics = spec_.metric_names.size();
  for (int e = begin; e < end; ++e) {
    const size_t i = static_cast<size_t>(e);
    const int32_t steps = ++episode_step_[i];
    episode_done_[i] = steps >= length ? 1 : 0;
    if (steps == length) scenario_->metrics(state_, e, &metrics_[i * n_metrics]);
  }
}

void ParticleEnv::set_state(int env, const double* agent_pos, const double* agent_vel,
                            const double* landmark_pos) {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("ParticleEnv::set_state: env " + std::to_string(env) + " not in [0, " +
                            std::to_string(num_envs()) + ")");
  }
  for (int a = 0; a < state_.n_agents; ++a) {
    const size_t i = state_.at(a, env);
    state_.agent_px[i] = agent_pos[2 * a];
    state_.agent_py[i] = agent_pos[2 * a + 1];
    state_.agent_vx[i] = agent_vel[2 * a];
    state_.agent_vy[i] = agent_vel[2 * a + 1];
  }
  for (int l = 0; l < state_.n_landmarks; ++l) {
    state_.landmark_px[state_.at(l, env)] = landmark_pos[2 * l];
    state_.landmark_py[state_.at(l, env)] = landmark_pos[2 * l + 1];
  }
  scenario_->observe(state_, env, env + 1, observations_.data());
  episode_step_[static_cast<size_t>(env)] = 0;
  episode_done_[static_cast<size_t>(env)] = 0;
  terminal_[static_cast<size_t>(env)] = 0;
}

void ParticleEnv::get_state(int env, double* agent_pos, double* agent_vel,
                            double* landmark_pos) const {
  for (int a = 0; a < state_.n_agents; ++a) {
    const size_t i = state_.at(a, env);
    agent_pos[2 * a] = state_.agent_px[i];
    agent_pos[2 * a + 1] = state_.agent_py[i];
    agent_vel[2 * a] = state_.agent_vx[i];
    agent_vel[2 * a + 1] = state_.agent_vy[i];
  }
  for (int l = 0; l < state_.n_landmarks; ++l) {
    landmark_pos[2 * l] = state_.landmark_px[state_.at(l, env)];
    landmark_pos[2 * l + 1] = state_.landmark_py[state_.at(l, env)];
  }
}

bool ParticleEnv::scene(int env, SceneFrame* out) const {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("ParticleEnv::scene: env " + std::to_string(env) + " not in [0, " +
                            std::to_string(num_envs()) + ")");
  }
  const ScenarioLayout& layout = scenario_->layout();
  // Episodes start in [-1, 1]^2; the world has no walls.
  *out = SceneFrame{};
  out->step = episode_step_[static_cast<size_t>(env)];
  out->agents.resize(static_cast<size_t>(state_.n_agents));
  for (int a = 0; a < state_.n_agents; ++a) {
    SceneAgent& agent = out->agents[static_cast<size_t>(a)];
    const size_t i = state_.at(a, env);
    agent.position = {state_.agent_px[i], state_.agent_py[i]};
    agent.radius = layout.agent_size;
  }
  out->targets.resize(static_cast<size_t>(state_.n_landmarks));
  for (int l = 0; l < state_.n_landmarks; ++l) {
    SceneTarget& target = out->targets[static_cast<size_t>(l)];
    const size_t i = state_.at(l, env);
    target.kind =
        layout.landmarks_are_areas ? SceneTarget::Kind::kArea : SceneTarget::Kind::kLandmark;
    target.position = {state_.landmark_px[i], state_.landmark_py[i]};
    target.radius = layout.landmark_size;
    target.reach_radius = layout.landmark_reach;
  }
  return true;
}

}  // namespace cimarl::sim::particle
