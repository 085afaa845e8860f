#include "nn/policy.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "common/algorithm_info.h"
#include "nn/functions.h"

namespace cimarl {
namespace {

// Slices start at multiples of 16 samples. Eigen's matrix product computes a column with
// different code depending on where it falls in the blocks of columns (full blocks of nr
// columns, or the remainder), so slices that start elsewhere would give actions that
// differ in the last bit from the unsliced batch's.
constexpr int kSliceAlign = 16;

int slice_size(int batch, int slices) {
  const int even = (batch + slices - 1) / slices;
  return std::min(batch, (even + kSliceAlign - 1) / kSliceAlign * kSliceAlign);
}

}  // namespace

ActionMode action_mode_for(const std::string& algorithm) {
  return algorithm_info(algorithm).categorical_actions ? ActionMode::kCategorical
                                                       : ActionMode::kGumbelSoftmax;
}

nn::MlpShape PolicyShape::actor_shape() const {
  nn::MlpShape s;
  s.input = obs_dim;
  s.hidden.assign(layers, hidden);
  s.output = act_dim;
  return s;
}

PolicySet::PolicySet(PolicyShape shape, int max_batch, int max_threads)
    : shape_(shape), actor_(shape.actor_shape()) {
  params_.assign(static_cast<size_t>(shape.n_agents) * actor_.num_params(), 0.0f);
  const int slices = std::max(1, std::min(max_threads, max_batch));
  ws_.assign(slices, nn::MlpWorkspace(actor_.shape(), max_batch));
  noise_.resize(static_cast<size_t>(shape.n_agents) * max_batch * shape.act_dim);
  max_batch_ = max_batch;
}

void PolicySet::init(Rng& rng) {
  for (int i = 0; i < shape_.n_agents; ++i) actor_.init(params(i), rng);
}

void PolicySet::act(const float* obs, int batch, bool explore, float temperature, Rng& rng,
                    float* actions, ThreadPool* pool) {
  const int n = shape_.n_agents, a = shape_.act_dim;
  if (batch < 1 || batch > max_batch_) {
    throw std::invalid_argument("PolicySet::act: batch " + std::to_string(batch) + " outside 1.." +
                                std::to_string(max_batch_));
  }
  const int threads = pool != nullptr ? pool->threads() : 1;
  const int per_slice = slice_size(batch, std::min(threads, static_cast<int>(ws_.size())));
  const int slices = (batch + per_slice - 1) / per_slice;
  if (explore) nn::fill_uniform_open(rng, n * batch * a, noise_.data());
  // One pointer and `this`: small enough for std::function to hold without allocating.
  const SliceJob job{obs, actions, batch, per_slice, explore, temperature};
  auto task = [this, &job](int s) { act_slice(job, s); };
  if (slices > 1) {
    pool->run(slices, task);
  } else {
    task(0);
  }
}

void PolicySet::act_slice(const SliceJob& job, int s) {
  const int n = shape_.n_agents, o = shape_.obs_dim, a = shape_.act_dim;
  const int begin = s * job.per_slice;
  const int count = std::min(job.per_slice, job.batch - begin);
  if (count <= 0) return;
  nn::MlpWorkspace& ws = ws_[s];
  for (int i = 0; i < n; ++i) {
    const size_t first = static_cast<size_t>(i) * job.batch + begin;
    actor_.forward(params(i), job.obs + first * o, count, ws);
    const float* z = ws.output().data();
    float* y = job.actions + first * a;
    float* g = job.explore ? noise_.data() + first * a : nullptr;
    if (g != nullptr) nn::uniform_to_gumbel(g, count * a);
    if (shape_.action_mode == ActionMode::kCategorical) {
      nn::one_hot_argmax(z, g, a, count, y);
    } else if (g != nullptr) {
      nn::perturbed_softmax(z, g, a, count, job.temperature, y);
    } else {
      nn::softmax(z, a, count, y);
    }
  }
}

}  // namespace cimarl
