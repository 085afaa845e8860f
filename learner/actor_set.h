// The agents' actors as an actor-critic algorithm trains them: the current parameters (a
// PolicySet, what workers act with), target copies, gradients and Adam states, with the
// gradient step, the soft update and the checkpoint entries every algorithm here shares.
#pragma once

#include <vector>

#include "common/random.h"
#include "learner/proto/checkpoint.pb.h"
#include "nn/mlp.h"
#include "nn/optim.h"
#include "nn/policy.h"

namespace cimarl {

class ActorSet {
 public:
  ActorSet() = default;
  // Initialises every actor from `init`; targets start as copies.
  ActorSet(const PolicyShape& shape, float lr, Rng& init);

  PolicySet& policy() { return policy_; }
  const PolicySet& policy() const { return policy_; }
  const nn::Mlp& net() const { return policy_.actor(); }
  float* params(int agent) { return policy_.params(agent); }
  const float* target(int agent) const { return targets_[agent].data(); }

  // Backward of actor `agent`'s last forward (on `obs`, activations in `ws`) for dL/dlogits
  // `grad_logits`, gradient-norm clip to `max_norm`, one Adam step. Agents may step in
  // parallel: each has its own gradient buffer and optimiser. A non-finite gradient or result
  // leaves the actor as it was (nn::Adam::step); the outcome says which.
  nn::StepOutcome step(int agent, const float* obs, const float* grad_logits, nn::MlpWorkspace& ws,
                       float max_norm);

  // target = (1 - tau) * target + tau * current, every agent.
  void soft_update(float tau);

  // "agent<i>/actor" (with its Adam state) and "agent<i>/actor_target".
  void save(proto::LearnerState* out) const;
  void load(const proto::LearnerState& in);

 private:
  PolicySet policy_;
  std::vector<nn::Params> targets_, grads_;
  std::vector<nn::Adam> adams_;
};

}  // namespace cimarl
