#include "nn/optim.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace cimarl::nn {
namespace {

using ArrayMap = Eigen::Map<Eigen::ArrayXf>;
using ConstArrayMap = Eigen::Map<const Eigen::ArrayXf>;

}  // namespace

Adam::Adam(int num_params, AdamOptions options)
    : options_(options), m_(num_params, 0.0f), v_(num_params, 0.0f) {
  if (num_params < 0) {
    throw std::invalid_argument("Adam num_params must not be negative, got " +
                                std::to_string(num_params));
  }
}

void Adam::step(float* params, const float* grads) {
  ++t_;
  const int n = num_params();
  const float b1 = options_.beta1;
  const float b2 = options_.beta2;
  // torch.optim.Adam (non-capturable, single tensor): step_size = lr / bc1 and
  // denom = sqrt(v) / sqrt(bc2) + eps, computed in double for the scalars.
  const double bc1 = 1.0 - std::pow(static_cast<double>(b1), static_cast<double>(t_));
  const double bc2 = 1.0 - std::pow(static_cast<double>(b2), static_cast<double>(t_));
  const float step_size = static_cast<float>(options_.lr / bc1);
  const float sqrt_bc2 = static_cast<float>(std::sqrt(bc2));
  const float eps = options_.eps;
  ArrayMap p(params, n);
  const ConstArrayMap g(grads, n);
  ArrayMap m(m_.data(), n);
  ArrayMap v(v_.data(), n);
  const float one_minus_b1 = static_cast<float>(1.0 - static_cast<double>(b1));
  const float one_minus_b2 = static_cast<float>(1.0 - static_cast<double>(b2));
  m = b1 * m + one_minus_b1 * g;
  v = b2 * v + one_minus_b2 * g.square();
  p -= step_size * m / (v.sqrt() / sqrt_bc2 + eps);
}

void Adam::set_state(int64_t steps, const Params& m, const Params& v) {
  if (steps < 0) {
    throw std::invalid_argument("Adam::set_state steps must not be negative, got " +
                                std::to_string(steps));
  }
  if (m.size() != m_.size() || v.size() != v_.size()) {
    throw std::invalid_argument("Adam::set_state moments have " + std::to_string(m.size()) +
                                " and " + std::to_string(v.size()) + " values, expected " +
                                std::to_string(m_.size()));
  }
  t_ = steps;
  m_ = m;
  v_ = v;
}

float clip_grad_norm(float* g, int n, float max_norm) {
  ArrayMap grads(g, n);
  // Accumulate in double: the norm over ~10^4 floats should not depend on summation order.
  const float norm = static_cast<float>(std::sqrt(grads.cast<double>().square().sum()));
  const float coef = max_norm / (norm + 1e-6f);
  if (coef < 1.0f) grads *= coef;
  return norm;
}

void polyak_update(float* target, const float* source, int n, float tau) {
  ArrayMap t(target, n);
  const ConstArrayMap s(source, n);
  t = (1.0f - tau) * t + tau * s;
}

}  // namespace cimarl::nn
