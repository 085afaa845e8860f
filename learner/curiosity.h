// Curiosity-inspired exploration (CIE, paper Sec. III-A) as a component an actor-critic
// algorithm with centralized critics takes on:
//   - N+1 random network distillation (RND) models: one global over the joint next
//     observation, one per agent over its own next observation;
//   - the global curiosity assignment (GCAM): P_i = softmax_i(e_i), r_cur_i = P_i * e_g
//     (paper eqs. 1, 2), or the ablations UNIFORM (e_g / N) and INDIVIDUAL (e_i).
// The softmax sees errors divided by a running std of each model's own errors
// (docs/spec/algorithms.md); the reward pays the raw errors unless curiosity.normalized_reward is
// set. RND inputs are normalised by running mean/std and clipped. Target and predictor are
// drawn independently with the RND reference's orthogonal init (gain sqrt 2, output 1,
// zero biases). GCAM's sharpness is reported as the batch mean of max_i P_i and of the
// entropy of P (the mean weight is 1/N whatever happens).
//
// One update round works in three phases so the per-batch work can run in parallel:
//   observe(batches)          serial: update input normalisers with the round's batches
//   compute_errors(slot, b)   parallel over slots: errors, predictor gradients per slot
//   assign()                  serial: error normalisers, r_cur per slot, predictor step
// Slot k holds the batch drawn for agent k; curiosity_reward(k) is agent k's r_cur.
#pragma once

#include <vector>

#include "common/proto/config.pb.h"
#include "common/random.h"
#include "common/transition.h"
#include "learner/algorithm.h"
#include "learner/intrinsic_reward.h"
#include "learner/nonfinite_counter.h"
#include "learner/running_stats.h"
#include "nn/mlp.h"
#include "nn/optim.h"

namespace cimarl {

class Curiosity final : public IntrinsicReward {
 public:
  Curiosity(const config::CuriosityConfig& cfg, const TransitionLayout& layout, int batch,
            Rng& init_rng);

  // observe, compute_errors on every slot (in parallel on `pool`), assign.
  void compute(const float* const* batches, ThreadPool& pool) override;
  const float* reward(int agent) const override { return curiosity_reward(agent); }

  int num_models() const { return static_cast<int>(models_.size()); }  // N + 1
  int num_slots() const { return layout_.n_agents; }

  void observe(const float* const* batches);
  void compute_errors(int slot, const float* rows);
  void assign();

  // r_cur for agent `slot` over its batch (batch floats), valid after assign().
  const float* curiosity_reward(int slot) const { return slots_[slot].r_cur.data(); }

  // Errors of the last compute_errors(slot): model 0 is global, model 1 + j agent j's.
  const float* raw_errors(int slot, int model) const {
    return slots_[slot].errors.data() + static_cast<size_t>(model) * batch_;
  }
  // The weight of agent `slot` in its own batch (GCAM: P_slot; UNIFORM 1/N; INDIVIDUAL 1),
  // valid after assign().
  const float* weights(int slot) const { return slots_[slot].weights.data(); }
  // The running std that divides model `model`'s errors before the softmax.
  double error_std(int model) const { return models_[model].error_stats.std(); }
  // The parameter blocks of model `model` (0 global, 1 + j agent j).
  const nn::Params& target_params(int model) const { return models_[model].target; }
  const nn::Params& predictor_params(int model) const { return models_[model].predictor; }
  const nn::Mlp& net(int model) const { return nets_[model]; }

  // Pure GCAM on given errors (no state): for each sample b, P_i = softmax over agents of
  // individual[j*batch + b]; out[b] = P_agent * global[b]. Exposed for tests.
  static void gcam(const float* global, const float* individual, int n_agents, int batch, int agent,
                   float* weights, float* out);

  // Appends "intrinsic/..." metrics of the last round, then the predictors' skipped steps
  // ("rnd/global/predictor/nonfinite_steps", ...).
  void append_metrics(std::vector<Metric>& out) const override;
  NonFiniteTotals nonfinite() const override { return nonfinite_.totals(); }

  void save(proto::LearnerState* out) const override;
  void load(const proto::LearnerState& in) override;

 private:
  struct Model {
    int input_offset;  // first row of its input inside a transition row
    int input_dim;
    nn::Params target, predictor;
    nn::Adam adam;
    RunningMeanStd input_stats;
    RunningMeanStd error_stats;
  };
  struct Slot {
    nn::Matrix input;                          // input_dim x batch, normalised (per model)
    nn::MlpWorkspace target_ws, predictor_ws;  // sized for the largest model
    nn::Matrix grad_out;
    std::vector<float> errors;          // num_models x batch
    std::vector<nn::Params> grads;      // per model predictor gradient
    std::vector<float> r_cur, weights;  // batch each
    std::vector<float> active;          // batch: the rows an individual model learns from
  };

  nn::Mlp net_for(int input_dim) const;

  NonFiniteCounter nonfinite_;  // slot m: model m's predictor
  config::CuriosityConfig cfg_;
  TransitionLayout layout_;
  int batch_;
  std::vector<nn::Mlp> nets_;  // per model (global shape differs from the individual ones)
  std::vector<Model> models_;
  std::vector<Slot> slots_;
  nn::Params grad_sum_;
  std::vector<float> scaled_;  // (N + 1) x batch: one slot's errors over their running std
  // Last-round summaries for metrics.
  std::vector<double> raw_mean_, norm_mean_, weight_mean_, r_cur_mean_;
  double gcam_max_p_ = 0, gcam_entropy_ = 0;
};

}  // namespace cimarl
