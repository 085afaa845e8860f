#include "learner/policy.h"

#include <cmath>

#include "learner/nn/functions.h"

namespace cimarl {
namespace {

// One-hot of the argmax of each column of `z` (+ Gumbel noise when rng is not null: a
// categorical sample of softmax(z), the Gumbel-max trick). Ties go to the first index.
void one_hot_argmax(const float* z, int dim, int batch, Rng* rng, float* y) {
  for (int j = 0; j < batch; ++j) {
    const float* col = z + static_cast<size_t>(j) * dim;
    float* out = y + static_cast<size_t>(j) * dim;
    int best = 0;
    double best_value = -INFINITY;
    for (int k = 0; k < dim; ++k) {
      const double v = col[k] + (rng != nullptr ? rng->gumbel() : 0.0);
      if (v > best_value) {
        best_value = v;
        best = k;
      }
    }
    for (int k = 0; k < dim; ++k) out[k] = k == best ? 1.0f : 0.0f;
  }
}

}  // namespace

ActionMode action_mode_for(const std::string& algorithm) {
  return algorithm == "maac" ? ActionMode::kCategorical : ActionMode::kGumbelSoftmax;
}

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
    if (shape_.action_mode == ActionMode::kCategorical) {
      one_hot_argmax(ws_.output().data(), a, batch, explore ? &rng : nullptr, y);
    } else if (explore) {
      nn::gumbel_softmax(ws_.output().data(), a, batch, temperature, rng, y);
    } else {
      nn::softmax(ws_.output().data(), a, batch, y);
    }
  }
}

}  // namespace cimarl
