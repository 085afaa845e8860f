// MAAC: Actor-Attention-Critic (Iqbal & Sha 2019), following the structure of the public
// code (shariqiqbal2810/MAAC, utils/critics.py AttentionCritic and algorithms/attention_sac.py).
//
// The critic is nn::AttentionCritic (nn/attention_critic.h), one module for all agents.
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
#include "learner/critic.h"
#include "learner/intrinsic_reward.h"
#include "learner/nonfinite_counter.h"
#include "nn/attention_critic.h"
#include "nn/mlp.h"
#include "nn/optim.h"

namespace cimarl {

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
  // Fields used, each for what it says (no field overrides another): seed, train.batch_size,
  // threads, gamma, tau, actor_lr, critic_lr, actor_reg, grad_clip (the actors' clip);
  // network.hidden/layers (the actors, which the rollout side builds from them too);
  // maac.hidden (the critic's width H), heads, reward_scale (alpha = 1 / reward_scale),
  // critic_grad_clip, critic_weight_decay. MAAC's own set (gamma 0.99, tau and both learning
  // rates 1e-3, critic width 128, critic clip 10 N, critic weight decay 1e-3, 4 updates per
  // round, 128-wide actors) is a config: configs/maac_simple_spread_own.pbtxt.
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
  const nn::AttentionCritic& critic() const { return critic_; }
  const nn::Params& critic_params() const { return ex_.params; }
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
    double actor_loss = 0, q_mean = 0, q_in_mean = 0, entropy = 0;
    int actor_slot = -1;  // in nonfinite_
  };
  // Q_ex, or CI-MAAC's Q_in: an attention critic under training (target_y: N x B) and the
  // figures of its last step.
  struct RoleCritic : Critic<nn::AttentionCritic::Workspace> {
    std::vector<double> loss;  // per agent
    double attention_reg = 0, grad_norm = 0;
  };

  // Categorical sample (one-hot) of softmax(logits) with agent's rng; writes log pi(a).
  void sample(Agent& ag, const float* logits, float* onehot, float* logp);
  void refresh_metrics();
  // Sets up c (parameters from `init`, workspaces, its NonFiniteCounter slot `name`).
  void start_critic(RoleCritic& c, Rng& init, const nn::AdamOptions& options,
                    const std::string& name);
  // One step of critic c on its target_y for the actions in act_ptr_.
  void critic_step(RoleCritic& c);
  bool dual() const { return curiosity_ != nullptr && dual_critic_; }

  std::string name_;
  TransitionLayout layout_;
  int batch_;
  float gamma_, tau_, critic_clip_, actor_clip_, actor_reg_, alpha_, weight_decay_;
  static constexpr float kAttentionReg = 1e-3f;
  nn::AttentionCritic critic_;                // the shape of both critics
  RoleCritic ex_;                             // Q_ex: MAAC's critic
  RoleCritic in_;                             // Q_in: CI-MAAC's intrinsic critic (dual critic only)
  nn::AttentionCritic::Workspace target_ws_;  // the target networks' forward, either critic
  std::vector<float> grad_q_;
  std::vector<float> active_;  // n x batch: 1 where agent i acted in the row (agent_rows.h)
  std::vector<int> n_active_;  // per agent
  std::vector<const float*> obs_ptr_, act_ptr_, next_obs_ptr_, next_act_ptr_, pol_act_ptr_;
  ActorSet actors_;
  std::vector<Agent> agents_;
  std::unique_ptr<ThreadPool> pool_;
  int64_t updates_ = 0;
  NonFiniteCounter nonfinite_;  // critics and actors, by checkpoint name
  std::vector<Metric> metrics_;
  // CI-MAAC only.
  std::unique_ptr<IntrinsicReward> curiosity_;
  bool dual_critic_ = false;
  float beta_ = 1.0f;
  std::vector<const float*> slot_batches_;
};

}  // namespace cimarl
