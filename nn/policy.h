// The agents' actors: what a rollout worker needs to act and what the learner broadcasts.
// All actors' parameters live in one contiguous block (agent after agent), so a policy
// update on the wire is one block, one version and one checksum.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/random.h"
#include "common/thread_pool.h"
#include "nn/mlp.h"

namespace cimarl {

// How act() turns logits into actions.
//   kGumbelSoftmax (the MADDPG family): exploring, a soft Gumbel-softmax sample; otherwise
//                  softmax(logits).
//   kCategorical   (maac): exploring, a one-hot categorical sample (Gumbel-max); otherwise
//                  the one-hot argmax (MAAC's onehot_from_logits).
enum class ActionMode { kGumbelSoftmax, kCategorical };

// The action mode an algorithm's actors act with ("maac": kCategorical).
ActionMode action_mode_for(const std::string& algorithm);

struct PolicyShape {
  int n_agents = 0;
  int obs_dim = 0;
  int act_dim = 0;
  int hidden = 64;
  int layers = 2;
  ActionMode action_mode = ActionMode::kGumbelSoftmax;

  nn::MlpShape actor_shape() const;
};

class PolicySet {
 public:
  PolicySet() = default;
  // `max_batch`: the most observations one act() call handles per agent; `max_threads`:
  // the most threads of the pools act() is given.
  PolicySet(PolicyShape shape, int max_batch, int max_threads = 1);

  const PolicyShape& shape() const { return shape_; }
  const nn::Mlp& actor() const { return actor_; }
  int params_per_agent() const { return actor_.num_params(); }
  int num_params() const { return static_cast<int>(params_.size()); }
  float* params(int agent = 0) { return params_.data() + agent * params_per_agent(); }
  const float* params(int agent = 0) const { return params_.data() + agent * params_per_agent(); }
  nn::Params& block() { return params_; }
  const nn::Params& block() const { return params_; }

  uint64_t version() const { return version_; }
  void set_version(uint64_t v) { version_ = v; }

  // Fills every actor with a fresh initialisation.
  void init(Rng& rng);

  // Chooses actions for `batch` observations of every agent.
  // obs: [agent][batch][obs_dim]; actions: [agent][batch][act_dim].
  // kGumbelSoftmax: explore, a soft Gumbel-softmax sample (temperature `temperature`) as in
  // training; otherwise softmax(logits), the evaluation protocol's noise-free action.
  // kCategorical: explore, a one-hot categorical sample; otherwise the one-hot argmax
  // (temperature unused).
  // With a pool, the batch is split into one slice per thread; the noise is still drawn
  // from rng in one sequence (agent, sample, action), so the actions do not depend on the
  // number of threads.
  void act(const float* obs, int batch, bool explore, float temperature, Rng& rng, float* actions,
           ThreadPool* pool = nullptr);

 private:
  struct SliceJob {
    const float* obs;
    float* actions;
    int batch;
    int per_slice;
    bool explore;
    float temperature;
  };
  // Acts for samples [s * per_slice, ...) of every agent with workspace s.
  void act_slice(const SliceJob& job, int s);

  PolicyShape shape_;
  nn::Mlp actor_;
  nn::Params params_;
  uint64_t version_ = 0;
  int max_batch_ = 0;
  std::vector<nn::MlpWorkspace> ws_;  // one per slice
  std::vector<float> noise_;          // [agent][batch][act_dim]: uniforms, then Gumbel noise
};

}  // namespace cimarl
