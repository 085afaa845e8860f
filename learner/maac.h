// MAAC: Actor-Attention-Critic (Iqbal & Sha 2019), following the structure of the public
// code (shariqiqbal2810/MAAC, utils/critics.py AttentionCritic and algorithms/attention_sac.py).
//
// Critic (one module for all agents, BatchNorm-free here):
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
//
// Algorithm (attention_sac.py), one update round = update_critic, update_policies,
// update_all_targets on ONE batch shared by all agents:
//   critic  y_i = r_i + gamma (1 - done) Q'_i(o', a') - alpha log pi'_i(a'_i | o'_i),
//           a'_j categorical samples of the target policies, alpha = 1 / reward_scale.
//           (MAAC's code subtracts the entropy term outside the discount and the done mask;
//           kept as in the code.)
//           loss = sum_i mean_b (Q_i - y_i)^2 + 1e-3 sum_i sum_k mean_{b,j}(l_kij^2);
//           gradients of the shared modules (extractors and state-action encoders, MAAC's
//           `shared_modules`) are divided by N before the clip.
//   policy  a_j categorical samples of the CURRENT policies for every agent;
//           c_i = alpha log pi_i(a_i) - (Q_i(a) - sum_a' pi_i(a') q_all_i(a')), detached;
//           pol_loss_i = mean_b(log pi_i(a_i) c_i) + actor_reg mean(logits_i^2).
//   targets Polyak with tau, critic and actors.
//
// CI-MAAC (algorithm "cimaac", or maac with curiosity.enabled): the curiosity component of
// CIMADDPG (RND + GCAM, learner/curiosity.h) on MAAC's critic. The round's one batch is every
// agent's slot. A second attention critic Q_in (same shape, own parameters) regresses on
//   y_in_i = r_cur_i + gamma (1 - done) Q'_in_i(o', a')      (no entropy term: it is in Q_ex)
// and the policy coefficients use q_all_i + beta q_all_in_i in place of q_all_i, the analogue
// of eq. 7. Ablation curiosity.dual_critic = false: one critic on r + r_cur.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/random.h"
#include "common/thread_pool.h"
#include "learner/actor_set.h"
#include "learner/algorithm.h"
#include "learner/intrinsic_reward.h"
#include "learner/nonfinite_counter.h"
#include "nn/mlp.h"
#include "nn/optim.h"

namespace cimarl {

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
    std::vector<nn::Matrix> xsa;  // [o_j; a_j], (O + A) x B
    std::vector<nn::MlpWorkspace> sa_ws, s_ws, val_ws, head_ws;
    std::vector<nn::Matrix> key, sel;                  // H x B per agent
    std::vector<nn::Matrix> logits, weights, dlogits;  // [i * N + j]: K x B (unscaled logits)
    std::vector<nn::Matrix> hin, dhin;                 // head inputs [s_i; u_i], 2H x B
    nn::Matrix q;                                      // B x N: column i is Q_i
    std::vector<nn::Matrix> tmp, dq_all, dsel, dkey, dval, de, ds, gxsa, gxs;
    std::vector<nn::Params> shared_grad;  // per agent, summed in agent order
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
  const nn::Mlp& sa_encoder() const { return sa_enc_; }
  const nn::Mlp& state_encoder() const { return s_enc_; }
  const nn::Mlp& value_extractor() const { return val_; }
  const nn::Mlp& head() const { return head_; }

  // PyTorch nn.Linear initialisation for every piece.
  void init(float* params, Rng& rng) const;
  Workspace make_workspace(int max_batch) const;

  // obs[i]: O x B, act[i]: A x B (column-major). Results: ws.q (B x N), q_all(ws, i).
  // pool: agents in parallel (may be null); results do not depend on its thread count.
  void forward(const float* params, const float* const* obs, const float* const* act, int batch,
               Workspace& ws, ThreadPool* pool) const;
  nn::ConstMatMap q_all(const Workspace& ws, int i) const { return ws.head_ws[i].output(); }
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
  nn::Mlp sa_enc_, s_enc_, val_, head_;
};

// MAAC's policy loss for one agent, on logits (A x B) and one-hot sampled actions.
// Coefficients (detached in the loss): c_b = alpha log pi(a_b) - (q_all[a_b] - sum_a pi(a)
// q_all[a]). Writes coef (B); returns the mean of q_all[a_b] (the sampled actions' Q).
double maac_policy_coefficients(const float* logits, const float* actions, const float* q_all,
                                int act_dim, int batch, float alpha, float* coef);
// L = mean_b(log pi(a_b) c_b) + reg mean(logits^2) with c held constant; returns L and, if
// grad_logits is not null, writes dL/dlogits = c_b / B (onehot(a_b) - pi_b) + 2 reg z / (A B).
double maac_policy_surrogate(const float* logits, const float* actions, const float* coef,
                             int act_dim, int batch, float reg, float* grad_logits);

class Maac final : public Algorithm {
 public:
  // Fields used: train.batch_size, train.threads, seed, maac.heads, maac.reward_scale,
  // network.hidden/layers (actors: the rollout side builds them from network.*), and
  //   maac.own_defaults = false (the paper's protocol): train.gamma, tau, actor_lr,
  //     critic_lr, grad_clip (actor and critic), actor_reg; critic width network.hidden.
  //   maac.own_defaults = true (MAAC's own): gamma 0.99, tau 1e-3, lr 1e-3 for both,
  //     critic width maac.hidden, critic clip 10 N, actor clip 0.5, actor_reg 1e-3 and
  //     critic Adam weight decay 1e-3 (MAAC's critic optimizer). Not set here: 4 updates
  //     per round (train.updates_per_round) and 128-wide actors (network.hidden): a config
  //     that wants MAAC's own set writes those fields explicitly.
  Maac(const config::ExperimentConfig& cfg, const TransitionLayout& layout);
  ~Maac() override;

  std::string name() const override { return name_; }
  const TransitionLayout& layout() const override { return layout_; }
  int batch_size() const override { return batch_; }
  int batches_per_round() const override { return 1; }  // one batch for all agents
  const PolicySet& policy() const override { return actors_.policy(); }
  void update_round(const float* const* batches) override;
  int64_t updates() const override { return updates_; }
  const std::vector<Metric>& metrics() const override { return metrics_; }
  NonFiniteTotals nonfinite() const override;
  void save(proto::LearnerState* out) const override;
  void load(const proto::LearnerState& in) override;

  // Read access for tests and tools.
  const AttentionCritic& critic() const { return critic_; }
  const nn::Params& critic_params() const { return critic_params_; }
  float gamma() const { return gamma_; }
  float tau() const { return tau_; }
  bool curious() const { return curiosity_ != nullptr; }
  // Replaces the curiosity component (tests: a fixed reward); needs a curious algorithm.
  void set_intrinsic_reward(std::unique_ptr<IntrinsicReward> reward);

 private:
  struct Agent {
    Rng rng;  // categorical samples of this agent's target and current policy
    nn::Matrix obs, act, next_obs, next_act, pol_act, grad_logits;
    std::vector<float> next_logp, coef;
    nn::Matrix q_total;        // A x B: q_all_i + beta q_all_in_i (CI-MAAC's policy step)
    std::vector<float> noise;  // act_dim x batch Gumbel noise of the last sample
    nn::MlpWorkspace actor_ws, target_actor_ws;
    double critic_loss = 0, critic_in_loss = 0, actor_loss = 0, q_mean = 0, q_in_mean = 0,
           entropy = 0;
    int actor_slot = -1;  // in nonfinite_
  };

  // Categorical sample (one-hot) of softmax(logits) with agent's rng; writes log pi(a).
  void sample(Agent& ag, const float* logits, float* onehot, float* logp);
  void refresh_metrics();
  // One critic step on targets y (N x B) for the actions in act_ptr_; returns nothing,
  // writes the per-agent losses through `loss_of`.
  void critic_step(nn::Params& params, nn::Adam& adam, const float* y, double Agent::*loss_of,
                   double* attention_reg, double* grad_norm);

  std::string name_;
  TransitionLayout layout_;
  int batch_;
  float gamma_, tau_, critic_clip_, actor_clip_, actor_reg_, alpha_, weight_decay_;
  static constexpr float kAttentionReg = 1e-3f;
  AttentionCritic critic_;
  nn::Params critic_params_, critic_target_, critic_grad_;
  nn::Adam critic_adam_;
  AttentionCritic::Workspace ws_, target_ws_;
  std::vector<float> target_y_, grad_q_;
  std::vector<float> active_;  // n x batch: 1 where agent i acted in the row (agent_rows.h)
  std::vector<int> n_active_;  // per agent
  std::vector<const float*> obs_ptr_, act_ptr_, next_obs_ptr_, next_act_ptr_, pol_act_ptr_;
  ActorSet actors_;
  std::vector<Agent> agents_;
  std::unique_ptr<ThreadPool> pool_;
  int64_t updates_ = 0;
  double attention_reg_ = 0, critic_grad_norm_ = 0;
  NonFiniteCounter nonfinite_;  // critics and actors, by checkpoint name
  int critic_slot_ = -1, critic_in_slot_ = -1;
  std::vector<Metric> metrics_;
  // CI-MAAC only.
  std::unique_ptr<IntrinsicReward> curiosity_;
  bool dual_critic_ = false;
  float beta_ = 1.0f;
  nn::Params critic_in_params_, critic_in_target_;
  nn::Adam critic_in_adam_;
  AttentionCritic::Workspace ws_in_;
  std::vector<float> target_y_in_;
  std::vector<const float*> slot_batches_;
  double attention_reg_in_ = 0, critic_in_grad_norm_ = 0;
};

}  // namespace cimarl
