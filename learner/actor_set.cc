#include "learner/actor_set.h"

#include <algorithm>
#include <string>

#include "learner/state_io.h"

namespace cimarl {

ActorSet::ActorSet(const PolicyShape& shape, float lr, Rng& init) : policy_(shape, 1) {
  policy_.init(init);
  nn::AdamOptions opt;
  opt.lr = lr;
  const int ap = policy_.params_per_agent();
  for (int i = 0; i < shape.n_agents; ++i) {
    targets_.emplace_back(policy_.params(i), policy_.params(i) + ap);
    grads_.emplace_back(ap, 0.0f);
    adams_.emplace_back(ap, opt);
  }
}

nn::StepOutcome ActorSet::step(int agent, const float* obs, const float* grad_logits,
                               nn::MlpWorkspace& ws, float max_norm) {
  nn::Params& grad = grads_[agent];
  float* params = policy_.params(agent);
  std::fill(grad.begin(), grad.end(), 0.0f);
  policy_.actor().backward(params, obs, grad_logits, ws, grad.data(), nullptr);
  nn::clip_grad_norm(grad.data(), static_cast<int>(grad.size()), max_norm);
  return adams_[agent].step(params, grad.data());
}

void ActorSet::soft_update(float tau) {
  const int ap = policy_.params_per_agent();
  for (size_t i = 0; i < targets_.size(); ++i) {
    nn::polyak_update(targets_[i].data(), policy_.params(static_cast<int>(i)), ap, tau);
  }
}

void ActorSet::save(proto::LearnerState* out) const {
  const int ap = policy_.params_per_agent();
  for (size_t i = 0; i < targets_.size(); ++i) {
    const std::string p = "agent" + std::to_string(i) + "/";
    save_network(out, p + "actor", policy_.params(static_cast<int>(i)), ap, &adams_[i]);
    save_network(out, p + "actor_target", targets_[i], nullptr);
  }
}

void ActorSet::load(const proto::LearnerState& in) {
  const int ap = policy_.params_per_agent();
  for (size_t i = 0; i < targets_.size(); ++i) {
    const std::string p = "agent" + std::to_string(i) + "/";
    load_network(in, p + "actor", policy_.params(static_cast<int>(i)), ap, &adams_[i]);
    load_network(in, p + "actor_target", targets_[i], nullptr);
  }
}

}  // namespace cimarl
