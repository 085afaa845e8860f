// Optimisation helpers over flat parameter blocks: Adam, gradient-norm clipping and
// Polyak (soft) target updates.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/mlp.h"

namespace cimarl::nn {

struct AdamOptions {
  float lr = 0.01f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
};

// What an optimiser step did. A step refused for a non-finite value leaves parameters,
// moments and step count as they were (the last good weights).
enum class StepOutcome {
  kApplied,
  kNonFiniteGradient,  // some gradient entry is NaN or infinite: nothing was touched
  kNonFiniteWeights,   // the step would have made a parameter or a moment non-finite
};
const char* step_outcome_name(StepOutcome outcome);  // "applied", "non-finite gradient", ...

// Adam as PyTorch's torch.optim.Adam (bias-corrected, eps added after the square root).
class Adam {
 public:
  Adam() = default;
  Adam(int num_params, AdamOptions options);

  // params -= lr * mhat / (sqrt(vhat) + eps), after updating the moments with grads;
  // refused (nothing changes) if grads or the result would hold a non-finite value.
  StepOutcome step(float* params, const float* grads);

  int num_params() const { return static_cast<int>(m_.size()); }
  const AdamOptions& options() const { return options_; }
  int64_t steps() const { return t_; }

  // State for checkpoints.
  const Params& first_moment() const { return m_; }
  const Params& second_moment() const { return v_; }
  void set_state(int64_t steps, const Params& m, const Params& v);

 private:
  AdamOptions options_;
  Params m_, v_;
  int64_t t_ = 0;
};

// Scales g so that its L2 norm is at most max_norm (torch.nn.utils.clip_grad_norm_:
// coefficient max_norm / (norm + 1e-6), applied only when below 1). Returns the norm
// before clipping.
float clip_grad_norm(float* g, int n, float max_norm);

// target = (1 - tau) * target + tau * source.
void polyak_update(float* target, const float* source, int n, float tau);

}  // namespace cimarl::nn
