#include "learner/policy.h"

#include "learner/nn/functions.h"

namespace cimarl {

nn::MlpShape PolicyShape::actor_shape() const {
  nn::MlpShape s;
  s.input = obs_dim;
  s.hidden.assign(layers, hidden);
  s.output = act_dim;
  return s;
}

PolicySet::PolicySet(PolicyShape shape, int max_batch)
    : shape_(shape), actor_(shape.actor_shape()) {
  params_.assign(static_cast<size_t>(shape.n_agents) * actor_.num_params(), 0.0f);
  ws_ = nn::MlpWorkspace(actor_.shape(), max_batch);
}

void PolicySet::init(Rng& rng) {
  for (int i = 0; i < shape_.n_agents; ++i) actor_.init(params(i), rng);
}

void PolicySet::act(const float* obs, int batch, bool explore, float temperature, Rng& rng,
                    float* actions) {
  const int o = shape_.obs_dim, a = shape_.act_dim;
  for (int i = 0; i < shape_.n_agents; ++i) {
    const float* x = obs + static_cast<size_t>(i) * batch * o;
    float* y = actions + static_cast<size_t>(i) * batch * a;
    actor_.forward(params(i), x, batch, ws_);
    if (explore) {
      nn::gumbel_softmax(ws_.output().data(), a, batch, temperature, rng, y);
    } else {
      nn::softmax(ws_.output().data(), a, batch, y);
    }
  }
}

}  // namespace cimarl
