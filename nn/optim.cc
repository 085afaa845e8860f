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

const char* step_outcome_name(StepOutcome outcome) {
  switch (outcome) {
    case StepOutcome::kApplied:
      return "applied";
    case StepOutcome::kNonFiniteGradient:
      return "non-finite gradient";
    case StepOutcome::kNonFiniteWeights:
      return "non-finite weights";
  }
  return "unknown";
}

Adam::Adam(int num_params, AdamOptions options)
    : options_(options), m_(num_params, 0.0f), v_(num_params, 0.0f) {
  if (num_params < 0) {
    throw std::invalid_argument("Adam num_params must not be negative, got " +
                                std::to_string(num_params));
  }
}

StepOutcome Adam::step(float* params, const float* grads) {
  const int n = num_params();
  const ConstArrayMap g(grads, n);
  if (!g.allFinite()) return StepOutcome::kNonFiniteGradient;
  const int64_t t = t_ + 1;
  const float b1 = options_.beta1;
  const float b2 = options_.beta2;
  // torch.optim.Adam (non-capturable, single tensor): step_size = lr / bc1 and
  // denom = sqrt(v) / sqrt(bc2) + eps, computed in double for the scalars.
  const double bc1 = 1.0 - std::pow(static_cast<double>(b1), static_cast<double>(t));
  const double bc2 = 1.0 - std::pow(static_cast<double>(b2), static_cast<double>(t));
  const float step_size = static_cast<float>(options_.lr / bc1);
  const float sqrt_bc2 = static_cast<float>(std::sqrt(bc2));
  const float eps = options_.eps;
  ArrayMap p(params, n);
  ArrayMap m(m_.data(), n);
  ArrayMap v(v_.data(), n);
  const float one_minus_b1 = static_cast<float>(1.0 - static_cast<double>(b1));
  const float one_minus_b2 = static_cast<float>(1.0 - static_cast<double>(b2));
  // The new state as expressions, checked before anything is written (no copy to restore).
  const auto m_new = b1 * m + one_minus_b1 * g;
  const auto v_new = b2 * v + one_minus_b2 * g.square();
  const auto p_new = p - step_size * m_new / (v_new.sqrt() / sqrt_bc2 + eps);
  if (!m_new.allFinite() || !v_new.allFinite() || !p_new.allFinite() || !std::isfinite(step_size)) {
    return StepOutcome::kNonFiniteWeights;
  }
  p = p_new;  // first: p_new reads the old moments
  m = m_new;
  v = v_new;
  t_ = t;
  return StepOutcome::kApplied;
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
