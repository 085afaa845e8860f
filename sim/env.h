// The environment interface every simulator implements: a batch of environments of one
// scenario stepped together. The particle world implements it now; the DART TurtleBot3
// world implements it later, so rollout, replay and learner code never name a simulator.
//
// Layouts are agent-major so that each agent's policy runs one batched forward pass:
//   observations  [agent][env][obs_dim]    float
//   actions       [agent][env][act_dim]    float (one-hot or probability vectors)
//   rewards       [agent][env]             float
//   metrics       [env][metric]            double (valid where episode_done[env] is set)
//
// Each env ends its episodes on its own step (terminal state or time limit); consumers
// count episodes per env and never assume the envs of a batch end together, although the
// fixed-length particle tasks always do.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/random.h"
#include "sim/scene.h"

namespace cimarl::sim {

// Immutable facts about a scenario, shared by all envs of a batch.
struct EnvSpec {
  std::string scenario;
  int n_agents = 0;
  int obs_dim = 0;  // the same for every agent
  int act_dim = 0;  // the same for every agent
  // The longest an episode lasts (its time limit); an env may end earlier. The particle
  // tasks have no early end: their episodes all last exactly this.
  int episode_length = 0;
  // What the scenario measures at the end of each episode, by name, in the order of
  // metrics(): {"coverage", "distance"} for the particle tasks; CSV columns, status and
  // evaluation keys are made from these names.
  std::vector<std::string> metric_names;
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
  // Per agent and env ([agent][env]): 1 once the agent's own episode is over (it reached its
  // goal or collided at this step or earlier), 0 while it acts; 0 again after its env resets.
  // nullptr: the scenario has no per-agent ends (the particle tasks).
  virtual const uint8_t* agent_done() const { return nullptr; }
  // Steps taken in the current episode of each env.
  virtual const int32_t* episode_step() const = 0;

  // Each env's random stream, for checkpoints: restoring env e's stream as it was just
  // before the reset that began its current episode, then resetting it, draws that
  // episode again (actor/rollout.h keeps these per env). 0 words: nothing to save.
  virtual int rng_words_per_env() const { return 0; }
  // Copies env `env`'s stream into out[0, rng_words_per_env()); does not allocate (it is
  // called at every episode end).
  virtual void get_env_rng(int /*env*/, uint64_t* /*out*/) const {}
  virtual void set_env_rng(int /*env*/, const uint64_t* /*words*/) {}

  // Writes what env `env` looks like now (after its last step; after an episode end, before
  // reset_done()) into *out and returns true; false when the simulator draws nothing.
  // Allocates; for renderers, never called on the training path.
  virtual bool scene(int /*env*/, SceneFrame* /*out*/) const { return false; }

  // All envs' streams, env-major (rng_words_per_env() words per env).
  std::vector<uint64_t> rng_state() const;
  // Throws std::invalid_argument unless `state` holds rng_words_per_env() words per env.
  void set_rng_state(const std::vector<uint64_t>& state);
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

// Throws std::invalid_argument naming the field unless num_envs >= 1 and threads >= 1
// (every simulator's batch checks this at construction).
inline void check_batch_options(const EnvOptions& options) {
  if (options.num_envs < 1) {
    throw std::invalid_argument("EnvOptions.num_envs must be >= 1, got " +
                                std::to_string(options.num_envs));
  }
  if (options.threads < 1) {
    throw std::invalid_argument("EnvOptions.threads must be >= 1, got " +
                                std::to_string(options.threads));
  }
}

// The options an experiment's config gives: scenario, env section, rollout.envs and
// rollout.threads, seed; stream_base 0. Callers change what differs (num_envs, seed,
// stream_base) afterwards.
EnvOptions env_options(const config::ExperimentConfig& cfg);

// Makes the batch for `options.scenario` with the simulator that knows it; throws
// std::invalid_argument naming the scenario and the known ones when it is unknown.
std::unique_ptr<VectorEnv> make_env(const EnvOptions& options);

// What make_env(options) would report as spec(), without building a world or loading a
// simulator (the replay service and the learner need only shapes and metric names).
// Throws std::invalid_argument as make_env does.
EnvSpec scenario_spec(const EnvOptions& options);
// scenario_spec(env_options(cfg)).
EnvSpec scenario_spec(const config::ExperimentConfig& cfg);

// How a caller builds env batches; empty means make_env. Tests pass their own to run the
// trainer and the evaluation on a VectorEnv of theirs.
using MakeEnvFn = std::function<std::unique_ptr<VectorEnv>(const EnvOptions&)>;

// The index of metric `name` in spec.metric_names; an empty name means the first metric
// (-1 when the scenario has none). Throws std::invalid_argument "<origin>: field <field> =
// '<name>': scenario '<scenario>' reports no such metric (it reports: ...)" otherwise.
int metric_index(const EnvSpec& spec, const std::string& name, const std::string& field,
                 const std::string& origin);

// Names of all scenarios make_env knows.
std::vector<std::string> scenario_names();

// Throws std::invalid_argument "<origin>: field scenario = '<name>': unknown scenario
// (known: ...)" unless make_env knows `name`.
void check_scenario(const std::string& name, const std::string& origin);

// check_scenario, then the env section for that scenario (reward variant, fidelity) and the
// metric names the config refers to (train.progress_metric): throws std::invalid_argument
// "<origin>: field <field> = '<value>': ..." when the scenario does not know a value.
void check_env(const config::ExperimentConfig& cfg, const std::string& origin);

}  // namespace cimarl::sim
