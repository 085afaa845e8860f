// A test-only VectorEnv whose envs end their episodes on different, seed-dependent steps
// and report metrics of their own names, as the robot worlds do: no consumer may assume
// that the envs of a batch end together or that a scenario reports coverage and distance.
//
// Env e draws from Rng::derive(seed, stream_base + e) at each reset: the episode's length
// (kMinLength..kMaxLength) and a mark in [0, 1). Both depend on that stream only, never
// on the actions, so which episodes an env draws can be compared across runs. An episode
// shorter than kMaxLength ends by a terminal state (the goal); one of kMaxLength by the
// time limit. Metrics at the end: success_rate (1 when it reached the goal),
// collision_rate (the mark) and steps_to_goal (its length).
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/random.h"
#include "sim/env.h"

namespace cimarl::testing {

class VariedLengthEnv final : public sim::VectorEnv {
 public:
  static constexpr int kAgents = 2, kObsDim = 3, kActDim = 2;
  static constexpr int kMinLength = 2, kMaxLength = 12;
  static constexpr int kSuccess = 0, kCollision = 1, kStepsToGoal = 2;  // metric indices

  static sim::EnvSpec test_spec() {
    sim::EnvSpec spec;
    spec.scenario = "test_varied_length";
    spec.n_agents = kAgents;
    spec.obs_dim = kObsDim;
    spec.act_dim = kActDim;
    spec.episode_length = kMaxLength;
    spec.metric_names = {"success_rate", "collision_rate", "steps_to_goal"};
    return spec;
  }

  explicit VariedLengthEnv(const sim::EnvOptions& options)
      : spec_(test_spec()), m_(options.num_envs) {
    if (m_ < 1) throw std::invalid_argument("VariedLengthEnv: num_envs must be >= 1");
    for (int e = 0; e < m_; ++e) {
      rngs_.push_back(Rng::derive(options.seed, options.stream_base + static_cast<uint64_t>(e)));
    }
    const size_t m = static_cast<size_t>(m_);
    length_.assign(m, 0);
    mark_.assign(m, 0.0);
    steps_.assign(m, 0);
    obs_.assign(static_cast<size_t>(kAgents) * m * kObsDim, 0.0f);
    rewards_.assign(static_cast<size_t>(kAgents) * m, 0.0f);
    terminal_.assign(m, 0);
    done_.assign(m, 0);
    metrics_.assign(m * spec_.metric_names.size(), 0.0);
    reset_all();
  }

  // The lengths and marks env e draws from its stream, episode after episode, for
  // computing what a consumer should have seen.
  static std::vector<std::pair<int, double>> draws(const sim::EnvOptions& options, int env,
                                                   int episodes) {
    Rng rng = Rng::derive(options.seed, options.stream_base + static_cast<uint64_t>(env));
    std::vector<std::pair<int, double>> out;
    out.reserve(episodes);

    out.reserve(episodes);

    out.reserve(episodes);

    for (int j = 0; j < episodes; ++j) out.push_back(draw(rng));
    return out;
  }

  const sim::EnvSpec& spec() const override { return spec_; }
  int num_envs() const override { return m_; }
  void reset_all() override {
    for (int e = 0; e < m_; ++e) reset_env(e);
  }
  void reset_done() override {
    for (int e = 0; e < m_; ++e) {
      if (done_[e]) reset_env(e);
    }
  }
  void step(const float* actions) override {
    const size_t m = static_cast<size_t>(m_);
    for (int e = 0; e < m_; ++e) {
      const int32_t t = ++steps_[e];
      for (int a = 0; a < kAgents; ++a) {
        // Rewarded for the first action component, so the policy matters to the return.
        rewards_[a * m + e] = actions[(a * m + e) * kActDim];
      }
      observe(e);
      done_[e] = t >= length_[e] ? 1 : 0;
      terminal_[e] = done_[e] && length_[e] < kMaxLength ? 1 : 0;
      if (done_[e]) {
        double* out = &metrics_[static_cast<size_t>(e) * spec_.metric_names.size()];
        out[kSuccess] = terminal_[e] ? 1.0 : 0.0;
        out[kCollision] = mark_[e];
        out[kStepsToGoal] = length_[e];
      }
    }
  }
  const float* observations() const override { return obs_.data(); }
  const float* rewards() const override { return rewards_.data(); }
  const uint8_t* terminal() const override { return terminal_.data(); }
  const uint8_t* episode_done() const override { return done_.data(); }
  const double* metrics() const override { return metrics_.data(); }
  const int32_t* episode_step() const override { return steps_.data(); }
  int rng_words_per_env() const override { return 4; }
  void get_env_rng(int env, uint64_t* out) const override { rngs_[env].get_state(out); }
  void set_env_rng(int env, const uint64_t* words) override { rngs_[env].set_state(words); }

 private:
  static std::pair<int, double> draw(Rng& rng) {
    const int length = kMinLength + static_cast<int>(rng.below(kMaxLength - kMinLength + 1));
    return {length, rng.uniform()};
  }
  void reset_env(int e) {
    const auto [length, mark] = draw(rngs_[e]);
    length_[e] = length;
    mark_[e] = mark;
    steps_[e] = 0;
    done_[e] = 0;
    terminal_[e] = 0;
    observe(e);
  }
  void observe(int e) {
    const size_t m = static_cast<size_t>(m_);
    for (int a = 0; a < kAgents; ++a) {
      float* o = &obs_[(a * m + e) * kObsDim];
      o[0] = static_cast<float>(steps_[e]) / kMaxLength;
      o[1] = static_cast<float>(mark_[e]);
      o[2] = static_cast<float>(a);
    }
  }

  sim::EnvSpec spec_;
  int m_;
  std::vector<Rng> rngs_;
  std::vector<int> length_;
  std::vector<double> mark_;
  std::vector<int32_t> steps_;
  std::vector<float> obs_, rewards_;
  std::vector<uint8_t> terminal_, done_;
  std::vector<double> metrics_;
};

// For TrainerOptions::make_env and evaluate().
inline sim::MakeEnvFn varied_length_envs() {
  return [](const sim::EnvOptions& options) -> std::unique_ptr<sim::VectorEnv> {
    return std::make_unique<VariedLengthEnv>(options);
  };
}

}  // namespace cimarl::testing
