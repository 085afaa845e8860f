// The MADDPG family of actor-critic learners with Gumbel-softmax actors:
//   ddpg      critics see the agent's own observation and action, Q_i(o_i, a_i);
//   maddpg    centralized critics Q_i(o_1..o_N, a_1..a_N);
//   cimaddpg  maddpg + Curiosity (RND + GCAM) + an intrinsic critic Q_in_i; the actor
//             ascends Q_ex_i + beta * Q_in_i (paper eq. 7). Ablation: a single critic on
//             r + r_cur (curiosity.dual_critic = false).
// Each round draws one batch per agent; the agents' updates are independent within a
// round (other agents' actions come from the batch), so they run in parallel.
#pragma once

#include <memory>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/random.h"
#include "common/thread_pool.h"
#include "learner/actor_set.h"
#include "learner/algorithm.h"
#include "learner/critic.h"
#include "learner/curiosity.h"
#include "learner/nonfinite_counter.h"
#include "nn/mlp.h"
#include "nn/optim.h"

namespace cimarl {

class ActorCritic final : public Algorithm {
 public:
  enum class CriticScope { kLocal, kCentralized };

  ActorCritic(const config::ExperimentConfig& cfg, const TransitionLayout& layout);
  ~ActorCritic() override;

  std::string name() const override { return name_; }
  const TransitionLayout& layout() const override { return layout_; }
  int batch_size() const override { return batch_; }
  int batches_per_round() const override { return layout_.n_agents; }
  const PolicySet& policy() const override { return actors_.policy(); }
  void update_round(const float* const* batches) override;
  int64_t updates() const override { return updates_; }
  // The weight of Q_in in the next actor update (curiosity.beta, annealed by
  // curiosity.beta_decay_rounds).
  float current_beta() const;
  const std::vector<Metric>& metrics() const override { return metrics_; }
  NonFiniteTotals nonfinite() const override;
  void save(proto::LearnerState* out) const override;
  void load(const proto::LearnerState& in) override;

  // Read access for tests and tools.
  const Curiosity* curiosity() const { return dynamic_cast<const Curiosity*>(curiosity_.get()); }
  // Replaces the curiosity component (tests: a fixed reward); the algorithm must have been
  // made with curiosity.
  void set_intrinsic_reward(std::unique_ptr<IntrinsicReward> reward);
  int critic_input_dim() const { return critic_in_; }

 private:
  using MlpCritic = Critic<nn::MlpWorkspace>;  // target_y: B
  struct Agent {
    MlpCritic ex;  // extrinsic critic (the only one without curiosity or with a single critic)
    MlpCritic in;  // intrinsic critic (dual critic only)
    Rng rng;       // Gumbel noise of this agent's updates
    // Workspaces, sized once for the batch.
    nn::Matrix critic_input, next_input, obs, actions, grad_input, grad_input2, grad_actions,
        grad_logits;
    std::vector<float> grad_q;
    std::vector<float> active;  // 1 where this agent acted in the batch's row (agent_rows.h)
    nn::MlpWorkspace actor_ws, target_actor_ws, target_critic_ws;
    double critic_loss = 0, critic_in_loss = 0, actor_loss = 0, q_mean = 0, q_in_mean = 0;
    int actor_slot = -1;  // in nonfinite_
  };

  void update_agent(int i, const float* rows);
  // mask: the rows that count (nullptr: all), n_active of them.
  void update_critic(Agent& a, MlpCritic& c, const float* mask, int n_active, double* loss);
  // Row of agent j's action inside a critic input column.
  int action_row(int j) const;
  void refresh_metrics();

  std::string name_;
  TransitionLayout layout_;
  CriticScope scope_;
  int batch_;
  float gamma_, tau_, grad_clip_, actor_reg_, temperature_, beta_;
  int64_t beta_decay_rounds_ = 0;
  bool dual_critic_;
  int critic_in_;
  nn::Mlp critic_net_;
  ActorSet actors_;
  std::vector<Agent> agents_;
  std::unique_ptr<IntrinsicReward> curiosity_;
  std::unique_ptr<ThreadPool> pool_;
  int64_t updates_ = 0;
  NonFiniteCounter nonfinite_;  // actors and critics, by checkpoint name
  std::vector<Metric> metrics_;
};

}  // namespace cimarl
