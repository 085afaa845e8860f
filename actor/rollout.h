// A rollout worker: steps a batch of environments with the current actors (exploring) and
// turns every env step into one transition row (common/transition.h). It knows nothing of
// replay, learner or transport; callers move the rows wherever they go.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "common/random.h"
#include "common/thread_pool.h"
#include "common/transition.h"
#include "nn/policy.h"
#include "sim/controllers.h"
#include "sim/env.h"

namespace cimarl {

struct EpisodeResult {
  double episode_return = 0;    // sum over steps of the mean reward over agents
  std::vector<double> metrics;  // the env's metrics at the last step (spec().metric_names)
  int env = 0;                  // the env it ran in
  int64_t env_episode = 0;      // its index among that env's episodes: 0, 1, 2 ...
  int steps = 0;                // its length
};

// What a checkpoint keeps of a worker's envs so that a resumed run draws the same
// episodes: per env, its stream as it was just before the reset that began its current
// episode, and how many episodes it has finished. A resumed worker begins every env's
// unfinished episode again from its start (what it had stepped of it is not undone).
struct RolloutResumeState {
  std::vector<uint64_t> env_rng;      // env-major, VectorEnv::rng_words_per_env() per env
  std::vector<int64_t> env_episodes;  // per env; empty: all 0 (checkpoints before these)
};

// Thrown by RolloutWorker::step when an actor gives a non-finite action (NaN or +-inf): its
// weights are finite but so large that the forward pass overflows (the learner blew them up),
// and a world stepped with such an action holds nothing but NaN from then on. Nothing would
// learn again, so the run stops, naming the agent, the env and the weights' version.
class NonFiniteActions : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class RolloutWorker {
 public:
  // Takes ownership of `env`; the policy's shapes must match the env's. `threads`: threads
  // the actors act on (slices of the envs); the actions do not depend on it.
  RolloutWorker(std::unique_ptr<sim::VectorEnv> env, const PolicyShape& policy_shape,
                float temperature, Rng rng, int threads = 1);

  sim::VectorEnv& env() { return *env_; }
  const TransitionLayout& layout() const { return layout_; }
  int num_envs() const { return env_->num_envs(); }
  PolicySet& policy() { return policy_; }

  // Replaces the actors' parameters (same shapes) and their version.
  void set_policy(const nn::Params& block, uint64_t version);
  // Acts with `controller` instead of the actors from the next step on (evaluation of a
  // hand-written controller, sim/controllers.h); an empty function returns to the actors.
  void set_controller(sim::ControllerFn controller) { controller_ = std::move(controller); }

  // Steps every env once; writes num_envs() rows into `rows` (row_width() floats each).
  // exploring: Gumbel-softmax samples; otherwise softmax(logits) (evaluation). Throws
  // NonFiniteActions, before the envs are stepped, when an action is not finite.
  void step(float* rows, bool exploring = true);

  // Episodes that ended in the last step, in env order.
  const std::vector<EpisodeResult>& finished() const { return finished_; }
  // Every env is at the start of an episode (true after construction and when all
  // episodes end together, as in the fixed-length particle tasks).
  bool at_episode_boundary() const;
  // Episodes finished per env.
  const std::vector<int64_t>& env_episodes() const { return env_episodes_; }

  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

  // What a checkpoint saves, valid after any step (envs need not be at a boundary).
  RolloutResumeState resume_state() const;
  // Restarts every env at the start of the episode it was in when `state` was taken, with
  // its episode count; throws std::invalid_argument when `state` does not fit the envs.
  void resume(const RolloutResumeState& state);

 private:
  void check_actions() const;  // throws NonFiniteActions

  std::unique_ptr<sim::VectorEnv> env_;
  TransitionLayout layout_;
  PolicySet policy_;
  sim::ControllerFn controller_;
  std::unique_ptr<ThreadPool> pool_;  // null with one thread
  float temperature_;
  Rng rng_;
  std::vector<float> actions_;
  std::vector<double> returns_;
  std::vector<EpisodeResult> finished_;
  std::vector<int64_t> env_episodes_;
  std::vector<int32_t> episode_steps_;  // steps of each env's current episode
  // Per env, the stream just before the reset that began its current episode.
  std::vector<uint64_t> episode_start_rng_;
  size_t rng_words_ = 0;  // per env
};

}  // namespace cimarl
