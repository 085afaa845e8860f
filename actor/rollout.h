// A rollout worker: steps a batch of environments with the current actors (exploring) and
// turns every env step into one transition row (replay/transition.h). It knows nothing of
// replay, learner or transport; callers move the rows wherever they go.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/random.h"
#include "common/thread_pool.h"
#include "learner/policy.h"
#include "replay/transition.h"
#include "sim/env.h"

namespace cimarl {

struct EpisodeResult {
  double episode_return = 0;    // sum over steps of the mean reward over agents
  std::vector<double> metrics;  // the env's metrics at the last step (spec().metric_names)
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

  // Steps every env once; writes num_envs() rows into `rows` (row_width() floats each).
  // exploring: Gumbel-softmax samples; otherwise softmax(logits) (evaluation).
  void step(float* rows, bool exploring = true);

  // Episodes that ended in the last step.
  const std::vector<EpisodeResult>& finished() const { return finished_; }
  // Every env is at the start of an episode (true after construction and when all
  // episodes end together, as in the fixed-length particle tasks).
  bool at_episode_boundary() const;

  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }

  // The envs' random streams as they were just before the resets of the last step in
  // which every episode ended: restoring them and calling env().reset_all() replays
  // those resets exactly (used to resume from a checkpoint).
  const std::vector<uint64_t>& boundary_env_rng() const { return boundary_env_rng_; }
  // Restores envs to the start of the episodes that followed such a boundary.
  void restart_from_boundary(const std::vector<uint64_t>& env_rng);

 private:
  std::unique_ptr<sim::VectorEnv> env_;
  TransitionLayout layout_;
  PolicySet policy_;
  std::unique_ptr<ThreadPool> pool_;  // null with one thread
  float temperature_;
  Rng rng_;
  std::vector<float> actions_;
  std::vector<double> returns_;
  std::vector<EpisodeResult> finished_;
  std::vector<uint64_t> boundary_env_rng_;
};

}  // namespace cimarl
