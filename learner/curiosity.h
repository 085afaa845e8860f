// Curiosity-inspired exploration (CIE, paper Sec. III-A) as a component an actor-critic
// algorithm with centralized critics takes on:
//   - N+1 random network distillation (RND) models: one global over the joint next
//     observation, one per agent over its own next observation;
//   - the global curiosity assignment (GCAM): P_i = softmax_i(e_i), r_cur_i = P_i * e_g
//     (paper eqs. 1, 2), or the ablations UNIFORM (e_g / N) and INDIVIDUAL (e_i).
// Errors entering the rewards are divided by a running std of each model's own errors
// (ALGORITHMS.md); RND inputs are normalised by running mean/std and clipped.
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
#include "learner/algorithm.h"
#include "learner/nn/mlp.h"
#include "learner/nn/optim.h"
#include "learner/running_stats.h"
#include "replay/transition.h"

namespace cimarl {

class Curiosity {
 public:
  Curiosity(const config::CuriosityConfig& cfg, const TransitionLayout& layout, int batch,
            Rng& init_rng);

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

  // Pure GCAM on given errors (no state): for each sample b, P_i = softmax over agents of
  // individual[j*batch + b]; out[b] = P_agent * global[b]. Exposed for tests.
  static void gcam(const float* global, const float* individual, int n_agents, int batch, int agent,
                   float* weights, float* out);

  // Appends "intrinsic/..." metrics of the last round.
  void append_metrics(std::vector<Metric>& out) const;

  void save(proto::LearnerState* out) const;
  void load(const proto::LearnerState& in);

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
  };

  nn::Mlp net_for(int input_dim) const;

  config::CuriosityConfig cfg_;
  TransitionLayout layout_;
  int batch_;
  std::vector<nn::Mlp> nets_;  // per model (global shape differs from the individual ones)
  std::vector<Model> models_;
  std::vector<Slot> slots_;
  nn::Params grad_sum_;
  // Last-round summaries for metrics.
  std::vector<double> raw_mean_, norm_mean_, weight_mean_, r_cur_mean_;
};

}  // namespace cimarl
