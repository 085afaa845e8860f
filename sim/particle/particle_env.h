// A batch of particle worlds of one scenario behind the VectorEnv interface, plus what
// parity checks need: exact initial states, double-precision actions and rewards, and
// the state itself.
#pragma once

#include <memory>
#include <vector>

#include "common/thread_pool.h"
#include "sim/env.h"
#include "sim/particle/scenario.h"
#include "sim/particle/world_state.h"

namespace cimarl::sim::particle {

class ParticleEnv final : public VectorEnv {
 public:
  // Validates `options` (num_envs >= 1, threads >= 1) and throws std::invalid_argument
  // naming the field; options.scenario is not read (the scenario is given).
  ParticleEnv(std::unique_ptr<const Scenario> scenario, const EnvOptions& options);

  const EnvSpec& spec() const override { return spec_; }
  int num_envs() const override { return state_.num_envs; }
  void reset_all() override;
  void step(const float* actions) override;
  void reset_done() override;
  const float* observations() const override { return observations_.data(); }
  const float* rewards() const override { return rewards_.data(); }
  const uint8_t* terminal() const override { return terminal_.data(); }
  const uint8_t* episode_done() const override { return episode_done_.data(); }
  const double* metrics() const override { return metrics_.data(); }
  const int32_t* episode_step() const override { return episode_step_.data(); }
  // Four words of xoshiro256** state per env.
  int rng_words_per_env() const override { return 4; }
  void get_env_rng(int env, uint64_t* out) const override {
    rngs_[static_cast<size_t>(env)].get_state(out);
  }
  void set_env_rng(int env, const uint64_t* words) override {
    rngs_[static_cast<size_t>(env)].set_state(words);
  }

  // step() with double actions [agent][env][5], as a double-precision reference records them.
  void step_f64(const double* actions);
  // This step's rewards before rounding to float, [agent][env].
  const double* rewards_f64() const { return rewards_f64_.data(); }

  // Puts env `env` at the start of an episode in exactly this state and writes its
  // observations; positions and velocities are [entity][2] (x, y).
  void set_state(int env, const double* agent_pos, const double* agent_vel,
                 const double* landmark_pos);
  void get_state(int env, double* agent_pos, double* agent_vel, double* landmark_pos) const;
  // Agents (positions, radius) and landmarks or target areas; the view is [-1, 1]^2.
  bool scene(int env, SceneFrame* out) const override;

  const WorldState& world() const { return state_; }
  const Scenario& scenario() const { return *scenario_; }

 private:
  struct StepTask;
  template <typename Action>
  void step_slices(const Action* actions);
  template <typename Action>
  void step_slice(const Action* actions, int begin, int end);
  void reset_env(int env);

  std::unique_ptr<const Scenario> scenario_;
  PhysicsParams physics_;
  EnvSpec spec_;
  WorldState state_;
  std::vector<Rng> rngs_;
  std::vector<double> force_x_, force_y_;  // [agent][env] scratch
  std::vector<float> observations_;
  std::vector<double> rewards_f64_;
  std::vector<float> rewards_;
  std::vector<uint8_t> terminal_, episode_done_;
  std::vector<double> metrics_;
  std::vector<int32_t> episode_step_;
  std::vector<int> slice_begin_;  // slice s is [slice_begin_[s], slice_begin_[s + 1])
  ThreadPool pool_;
};

}  // namespace cimarl::sim::particle
