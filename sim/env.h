// The environment interface every simulator implements: a batch of environments of one
// scenario stepped together. The particle world implements it now; the DART TurtleBot3
// world implements it later, so rollout, replay and learner code never name a simulator.
//
// Layouts are agent-major so that each agent's policy runs one batched forward pass:
//   observations  [agent][env][obs_dim]    float
//   actions       [agent][env][act_dim]    float (one-hot or probability vectors)
//   rewards       [agent][env]             float
//   metrics       [env][metric]            double (valid where episode_done[env] is set)
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/random.h"

namespace cimarl::sim {

// Immutable facts about a scenario, shared by all envs of a batch.
struct EnvSpec {
  std::string scenario;
  int n_agents = 0;
  int obs_dim = 0;         // the same for every agent
  int act_dim = 0;         // the same for every agent
  int episode_length = 0;  // fixed length; no early termination in the particle tasks
  std::vector<std::string> metric_names;  // e.g. {"coverage", "distance"}
};

class VectorEnv {
 public:
  virtual ~VectorEnv() = default;

  virtual const EnvSpec& spec() const = 0;
  virtual int num_envs() const = 0;

  // Starts a new episode in every environment (each draws from its own random stream).
  virtual void reset_all() = 0;

  // Applies `actions` to every environment and advances one step. Afterwards
  // observations() holds the next observations, rewards() this step's rewards,
  // terminal()/episode_done() the end flags and, for finished envs, metrics() holds
  // the metrics of the last step. A finished env stays finished until reset_done().
  virtual void step(const float* actions) = 0;

  // Starts a new episode in each environment whose episode has ended.
  virtual void reset_done() = 0;

  virtual const float* observations() const = 0;  // [agent][env][obs_dim]
  virtual const float* rewards() const = 0;       // [agent][env]
  // Per env: the episode ended this step by a terminal state (bootstrapping stops).
  virtual const uint8_t* terminal() const = 0;
  // Per env: the episode ended this step (terminal or time limit).
  virtual const uint8_t* episode_done() const = 0;
  virtual const double* metrics() const = 0;  // [env][metric]
  // Steps taken in the current episode of each env.
  virtual const int32_t* episode_step() const = 0;

  // The random streams of all envs, for checkpoints: restoring them at an episode
  // boundary makes a resumed run draw the same episodes as an uninterrupted one.
  virtual std::vector<uint64_t> rng_state() const { return {}; }
  virtual void set_rng_state(const std::vector<uint64_t>& /*state*/) {}
};

// Options for making an environment batch.
struct EnvOptions {
  std::string scenario;
  int num_envs = 1;
  uint64_t seed = 1;                // run seed; env k uses Rng::derive(seed, stream_base + k)
  uint64_t stream_base = 0;         // distinct per worker so workers draw different episodes
  int threads = 1;                  // threads stepping the batch
  std::string reward_variant;       // env.reward_variant (empty: the scenario's default)
  std::string fidelity = "planar";  // env.fidelity (TurtleBot3 world)
  double goal_range = 1.6;          // env.goal_range (TurtleBot3 world)
  double goal_separation = 0.6;     // env.goal_separation (TurtleBot3 world)
};

// The options an experiment's config gives: scenario, env section, rollout.envs and
// rollout.threads, seed; stream_base 0. Callers change what differs (num_envs, seed,
// stream_base) afterwards.
EnvOptions env_options(const config::ExperimentConfig& cfg);

// Makes the batch for `options.scenario`; throws std::invalid_argument naming the
// scenario and the known ones when it is unknown.
std::unique_ptr<VectorEnv> make_env(const EnvOptions& options);

// Names of all scenarios make_env knows.
std::vector<std::string> scenario_names();

// Throws std::invalid_argument "<origin>: field scenario = '<name>': unknown scenario
// (known: ...)" unless make_env knows `name`.
void check_scenario(const std::string& name, const std::string& origin);

// check_scenario, then the env section for that scenario (reward variant, fidelity):
// throws std::invalid_argument "<origin>: field env.<name> = '<value>': ..." when the
// scenario does not know a value.
void check_env(const config::ExperimentConfig& cfg, const std::string& origin);

}  // namespace cimarl::sim
