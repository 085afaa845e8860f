// The attention critic of MAAC (Iqbal & Sha 2019), following the public code
// (shariqiqbal2810/MAAC, utils/critics.py AttentionCritic); one module for all agents,
// BatchNorm-free here:
//   e_j = lrelu(W_sa_j [o_j; a_j] + b)          state-action encoder, per agent   (H)
//   s_i = lrelu(W_s_i o_i + b)                   state encoder, per agent          (H)
//   per head k (K heads of d = H / K), SHARED across agents:
//     key_kj = K_k e_j (no bias), sel_ki = S_k s_i (no bias), val_kj = lrelu(V_k e_j + c_k)
//     l_kij  = sel_ki . key_kj  (j != i),  w_kij = softmax_j(l_kij / sqrt(d))
//     u_ki   = sum_{j != i} w_kij val_kj
//   q_all_i = head_i([s_i; u_1i; ...; u_Ki])    Linear(2H -> H) + lrelu, Linear(H -> A)
//   Q_i(o, a) = q_all_i . a_i                    (= the gather at a_i for one-hot actions)
// The K heads' key, selector and value extractors are stored stacked as one H x H matrix
// each (rows k*d .. k*d + d - 1 are head k): the same function as K separate Linear(H -> d).
// The algorithm that trains it is learner/maac.h.
#pragma once

#include <vector>

#include "common/random.h"
#include "common/thread_pool.h"
#include "nn/mlp.h"

namespace cimarl::nn {

struct AttentionCriticShape {
  int n_agents = 0;  // at least 2 (attention over the other agents)
  int obs_dim = 0;
  int act_dim = 0;
  int hidden = 128;           // H; a multiple of heads
  int heads = 4;              // K
  float leaky_slope = 0.01f;  // PyTorch's F.leaky_relu default
};

// The attention critic of all agents over one flat parameter block. Layout:
//   [ key H x H | selector H x H | value Mlp(H -> H) | sa_encoder_0 .. sa_encoder_{N-1} |
//     state_encoder_0 .. | head_0 .. ]
// [key_offset(), shared_end()) is MAAC's `shared_modules` (extractors + state-action
// encoders): their gradients are scaled by 1/N in the update.
class AttentionCritic {
 public:
  // Forward activations and backward scratch, sized once for `max_batch` samples.
  struct Workspace {
    int batch = 0;
    std::vector<Matrix> xsa;  // [o_j; a_j], (O + A) x B
    std::vector<MlpWorkspace> sa_ws, s_ws, val_ws, head_ws;
    std::vector<Matrix> key, sel;                  // H x B per agent
    std::vector<Matrix> logits, weights, dlogits;  // [i * N + j]: K x B (unscaled logits)
    std::vector<Matrix> hin, dhin;                 // head inputs [s_i; u_i], 2H x B
    Matrix q;                                      // B x N: column i is Q_i
    std::vector<Matrix> tmp, dq_all, dsel, dkey, dval, de, ds, gxsa, gxs;
    std::vector<Params> shared_grad;  // per agent, summed in agent order
  };

  AttentionCritic() = default;
  explicit AttentionCritic(AttentionCriticShape shape);

  const AttentionCriticShape& shape() const { return shape_; }
  int num_params() const { return num_params_; }
  int key_offset() const { return 0; }
  int selector_offset() const { return h2_; }
  int value_offset() const { return 2 * h2_; }
  int sa_encoder_offset(int i) const;
  int state_encoder_offset(int i) const;
  int head_offset(int i) const;
  int shared_end() const { return sa_encoder_offset(shape_.n_agents); }
  const Mlp& sa_encoder() const { return sa_enc_; }
  const Mlp& state_encoder() const { return s_enc_; }
  const Mlp& value_extractor() const { return val_; }
  const Mlp& head() const { return head_; }

  // PyTorch nn.Linear initialisation for every piece.
  void init(float* params, Rng& rng) const;
  Workspace make_workspace(int max_batch) const;

  // obs[i]: O x B, act[i]: A x B (column-major). Results: ws.q (B x N), q_all(ws, i).
  // pool: agents in parallel (may be null); results do not depend on its thread count.
  void forward(const float* params, const float* const* obs, const float* const* act, int batch,
               Workspace& ws, ThreadPool* pool) const;
  ConstMatMap q_all(const Workspace& ws, int i) const { return ws.head_ws[i].output(); }
  // sum_i sum_k mean_{b, j != i} l_kij^2 of the last forward (no coefficient).
  double attention_logit_penalty(const Workspace& ws) const;

  // Backward of L(Q) + reg * attention_logit_penalty() for the last forward.
  // grad_q: N x B (agent after agent), dL/dQ_i. grad_params (if not null): dL/dparams is
  // ADDED. grad_obs[i] / grad_act[i] (if the array is not null): dL/do_i, dL/da_i WRITTEN.
  void backward(const float* params, const float* const* obs, const float* const* act,
                const float* grad_q, float reg, Workspace& ws, ThreadPool* pool, float* grad_params,
                float* const* grad_obs, float* const* grad_act) const;

 private:
  void forward_encode(const float* params, const float* obs, const float* act, int j,
                      Workspace& ws) const;
  void forward_attend(const float* params, const float* act, int i, Workspace& ws) const;
  void backward_heads(const float* params, const float* act, const float* grad_q, float reg, int i,
                      Workspace& ws, float* grad_params, float* grad_act) const;
  void backward_encoders(const float* params, const float* obs, int j, Workspace& ws,
                         float* grad_params, float* grad_obs, float* grad_act) const;

  AttentionCriticShape shape_;
  int h2_ = 0, d_ = 0, num_params_ = 0;
  Mlp sa_enc_, s_enc_, val_, head_;
};

}  // namespace cimarl::nn
