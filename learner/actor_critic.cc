#include "learner/actor_critic.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "common/random_streams.h"
#include "learner/agent_rows.h"
#include "learner/maac.h"
#include "learner/state_io.h"
#include "nn/functions.h"

namespace cimarl {
namespace {

nn::MlpShape mlp(int in, int hidden, int layers, int out) {
  nn::MlpShape s;
  s.input = in;
  s.hidden.assign(layers, hidden);
  s.output = out;
  return s;
}

// Copies `rows` rows starting at `first` of a row-major batch (B x W, so column-major W x B)
// into dst (column-major rows x B, leading dimension dst.rows()) starting at dst_row.
void copy_rows(const float* batch, int width, int first, int rows, int n, nn::Matrix& dst,
               int dst_row) {
  const nn::ConstMatMap src(batch, width, n);
  dst.block(dst_row, 0, rows, n) = src.middleRows(first, rows);
}

}  // namespace

ActorCritic::ActorCritic(const config::ExperimentConfig& cfg, const TransitionLayout& layout)
    : name_(cfg.algorithm()),
      layout_(layout),
      scope_(cfg.algorithm() == "ddpg" ? CriticScope::kLocal : CriticScope::kCentralized),
      batch_(cfg.train().batch_size()),
      gamma_(cfg.train().gamma()),
      tau_(cfg.train().tau()),
      grad_clip_(cfg.train().grad_clip()),
      actor_reg_(cfg.train().actor_reg()),
      temperature_(cfg.train().gumbel_temperature()),
      beta_(cfg.curiosity().beta()),
      beta_decay_rounds_(cfg.curiosity().beta_decay_rounds()) {
  const bool curious = cfg.algorithm() == "cimaddpg" || cfg.curiosity().enabled();
  if (curious && scope_ == CriticScope::kLocal) {
    throw std::invalid_argument("curiosity needs centralized critics; algorithm 'ddpg' has none");
  }
  dual_critic_ = curious && cfg.curiosity().dual_critic();
  const int n = layout.n_agents, o = layout.obs_dim, a = layout.act_dim;
  critic_in_ = scope_ == CriticScope::kCentralized ? n * (o + a) : o + a;
  const int hidden = cfg.network().hidden(), layers = cfg.network().layers();
  critic_net_ = nn::Mlp(mlp(critic_in_, hidden, layers, 1));

  const uint64_t seed = cfg.seed();
  Rng init = Rng::derive(seed, streams::kActorInit);
  // Intrinsic critics draw from their own stream, so that actors and extrinsic critics
  // start the same with or without curiosity (CIMADDPG with beta 0 is then MADDPG).
  Rng init_in = Rng::derive(seed, streams::kIntrinsicInit);
  actors_ = ActorSet(PolicyShape{n, o, a, hidden, layers}, cfg.train().actor_lr(), init);

  nn::AdamOptions critic_opt;
  critic_opt.lr = cfg.train().critic_lr();
  const int cp = critic_net_.num_params();
  const nn::Mlp& actor = actors_.net();
  agents_.resize(n);
  for (int i = 0; i < n; ++i) {
    Agent& ag = agents_[i];
    for (MlpCritic* c : {&ag.ex, &ag.in}) {
      c->ws = nn::MlpWorkspace(critic_net_.shape(), batch_);
      c->target_y.resize(batch_);
      if (c == &ag.in && !dual_critic_) break;
      nn::Params initial(cp);
      critic_net_.init(initial.data(), c == &ag.in ? init_in : init);
      c->start(std::move(initial), critic_opt);
      c->nonfinite_slot =
          nonfinite_.add("agent" + std::to_string(i) + (c == &ag.in ? "/critic_in" : "/critic_ex"));
    }
    ag.actor_slot = nonfinite_.add("agent" + std::to_string(i) + "/actor");
    ag.rng = Rng::derive(seed, streams::agent(static_cast<uint64_t>(i)));
    ag.critic_input.resize(critic_in_, batch_);
    ag.next_input.resize(critic_in_, batch_);
    ag.obs.resize(o, batch_);
    ag.actions.resize(a, batch_);
    ag.grad_input.resize(critic_in_, batch_);
    ag.grad_input2.resize(critic_in_, batch_);
    ag.grad_actions.resize(a, batch_);
    ag.grad_logits.resize(a, batch_);
    ag.grad_q.resize(batch_);
    ag.active.resize(batch_);
    ag.actor_ws = nn::MlpWorkspace(actor.shape(), batch_);
    ag.target_actor_ws = nn::MlpWorkspace(actor.shape(), batch_);
    ag.target_critic_ws = nn::MlpWorkspace(critic_net_.shape(), batch_);
  }
  if (curious) {
    Rng rnd_init = Rng::derive(seed, streams::kRndInit);
    curiosity_ = std::make_unique<Curiosity>(cfg.curiosity(), layout, batch_, rnd_init);
  }
  pool_ = std::make_unique<ThreadPool>(std::min(cfg.train().threads(), n));
  refresh_metrics();
}

ActorCritic::~ActorCritic() = default;

int ActorCritic::action_row(int j) const {
  return scope_ == CriticScope::kCentralized
             ? layout_.n_agents * layout_.obs_dim + j * layout_.act_dim
             : layout_.obs_dim;
}

void ActorCritic::update_round(const float* const* batches) {
  const int n = layout_.n_agents;
  if (curiosity_) {
    curiosity_->compute(batches, *pool_);
  }
  pool_->run(n, [&](int i) { update_agent(i, batches[i]); });
  actors_.soft_update(tau_);
  const int cp = critic_net_.num_params();
  for (int i = 0; i < n; ++i) {
    Agent& ag = agents_[i];
    nn::polyak_update(ag.ex.target.data(), ag.ex.params.data(), cp, tau_);
    if (dual_critic_) nn::polyak_update(ag.in.target.data(), ag.in.params.data(), cp, tau_);
  }
  ++updates_;
  actors_.policy().set_version(static_cast<uint64_t>(updates_));
  refresh_metrics();
}

void ActorCritic::update_critic(Agent& ag, MlpCritic& c, const float* mask, int n_active,
                                double* loss) {
  critic_net_.forward(c.params.data(), ag.critic_input.data(), batch_, c.ws);
  *loss = nn::masked_mse_loss(c.ws.output().data(), c.target_y.data(), mask, n_active, batch_,
                              ag.grad_q.data());
  std::fill(c.grad.begin(), c.grad.end(), 0.0f);
  critic_net_.backward(c.params.data(), ag.critic_input.data(), ag.grad_q.data(), c.ws,
                       c.grad.data(), nullptr);
  nn::clip_grad_norm(c.grad.data(), static_cast<int>(c.grad.size()), grad_clip_);
  nonfinite_.record(c.nonfinite_slot, *loss, c.adam.step(c.params.data(), c.grad.data()));
}

void ActorCritic::update_agent(int i, const float* rows) {
  Agent& ag = agents_[i];
  const int n = layout_.n_agents, o = layout_.obs_dim, a = layout_.act_dim;
  const int w = layout_.row_width();
  const bool central = scope_ == CriticScope::kCentralized;
  const nn::Mlp& actor = actors_.net();
  const nn::ConstMatMap batch(rows, w, batch_);
  // Rows where this agent's own episode was already over take no part in its losses.
  const int n_active = active_rows(rows, layout_, i, batch_, ag.active.data());
  if (n_active == 0) return;  // nothing of this agent in the batch: no step
  const float* mask = n_active < batch_ ? ag.active.data() : nullptr;

  // Critic inputs: (o, a) as stored and (o', a' from the target actors).
  const int first = central ? 0 : i, last = central ? n : i + 1;
  for (int j = first; j < last; ++j) {
    const int obs_row = central ? j * o : 0;
    copy_rows(rows, w, layout_.obs_offset(j), o, batch_, ag.critic_input, obs_row);
    copy_rows(rows, w, layout_.act_offset(j), a, batch_, ag.critic_input, action_row(j));
    copy_rows(rows, w, layout_.next_obs_offset(j), o, batch_, ag.next_input, obs_row);
    ag.obs = ag.next_input.block(obs_row, 0, o, batch_);
    actor.forward(actors_.target(j), ag.obs.data(), batch_, ag.target_actor_ws);
    nn::gumbel_softmax(ag.target_actor_ws.output().data(), a, batch_, temperature_, ag.rng,
                       ag.actions.data());
    ag.next_input.block(action_row(j), 0, a, batch_) = ag.actions;
  }

  // Targets: y = r + gamma * (1 - terminal) * (1 - done_i) * Q'(o', a').
  const auto reward = batch.row(layout_.reward_offset(i));
  const auto terminal = batch.row(layout_.terminal_offset());
  const auto done = batch.row(layout_.done_offset(i));
  const float* r_cur = curiosity_ ? curiosity_->reward(i) : nullptr;
  critic_net_.forward(ag.ex.target.data(), ag.next_input.data(), batch_, ag.target_critic_ws);
  const float* q_next = ag.target_critic_ws.output().data();
  for (int b = 0; b < batch_; ++b) {
    const float bootstrap = gamma_ * ((1.0f - terminal(b)) * (1.0f - done(b))) * q_next[b];
    ag.ex.target_y[b] = reward(b) + bootstrap;
    if (r_cur != nullptr && !dual_critic_) ag.ex.target_y[b] += r_cur[b];  // single-critic ablation
  }
  if (dual_critic_) {
    critic_net_.forward(ag.in.target.data(), ag.next_input.data(), batch_, ag.target_critic_ws);
    const float* q_in_next = ag.target_critic_ws.output().data();
    for (int b = 0; b < batch_; ++b) {
      ag.in.target_y[b] =
          r_cur[b] + gamma_ * ((1.0f - terminal(b)) * (1.0f - done(b))) * q_in_next[b];
    }
  }
  update_critic(ag, ag.ex, mask, n_active, &ag.critic_loss);
  if (dual_critic_) update_critic(ag, ag.in, mask, n_active, &ag.critic_in_loss);

  // Actor: ascend Q_ex (+ beta * Q_in) with a_i a Gumbel-softmax sample of the current
  // actor and the other agents' actions from the batch.
  float* params = actors_.params(i);
  ag.obs = ag.critic_input.block(central ? i * o : 0, 0, o, batch_);
  actor.forward(params, ag.obs.data(), batch_, ag.actor_ws);
  const float* logits = ag.actor_ws.output().data();
  nn::gumbel_softmax(logits, a, batch_, temperature_, ag.rng, ag.actions.data());
  ag.critic_input.block(action_row(i), 0, a, batch_) = ag.actions;

  const float scale = -1.0f / batch_;
  critic_net_.forward(ag.ex.params.data(), ag.critic_input.data(), batch_, ag.ex.ws);
  double q_sum = 0;
  for (int b = 0; b < batch_; ++b) q_sum += ag.ex.ws.output().data()[b];
  std::fill(ag.grad_q.begin(), ag.grad_q.end(), scale);
  critic_net_.backward(ag.ex.params.data(), ag.critic_input.data(), ag.grad_q.data(), ag.ex.ws,
                       nullptr, ag.grad_input.data());
  ag.grad_actions = ag.grad_input.block(action_row(i), 0, a, batch_);
  const float beta = current_beta();
  if (dual_critic_ && beta != 0.0f) {
    critic_net_.forward(ag.in.params.data(), ag.critic_input.data(), batch_, ag.in.ws);
    double q_in_sum = 0;
    for (int b = 0; b < batch_; ++b) q_in_sum += ag.in.ws.output().data()[b];
    q_sum += beta * q_in_sum;
    ag.q_in_mean = q_in_sum / batch_;
    std::fill(ag.grad_q.begin(), ag.grad_q.end(), scale * beta);
    critic_net_.backward(ag.in.params.data(), ag.critic_input.data(), ag.grad_q.data(), ag.in.ws,
                         nullptr, ag.grad_input2.data());
    ag.grad_actions += ag.grad_input2.block(action_row(i), 0, a, batch_);
  }
  nn::softmax_backward(ag.actions.data(), ag.grad_actions.data(), a, batch_, temperature_,
                       ag.grad_logits.data());
  // Regularizer actor_reg * mean(logits^2) over all batch x action entries.
  const float reg_scale = 2.0f * actor_reg_ / (static_cast<float>(batch_) * a);
  const nn::ConstMatMap logit_map(logits, a, batch_);
  ag.grad_logits += reg_scale * logit_map;
  nn::mask_columns(ag.grad_logits.data(), a, batch_, mask, n_active);  // the mean over active rows
  const nn::StepOutcome actor_step =
      actors_.step(i, ag.obs.data(), ag.grad_logits.data(), ag.actor_ws, grad_clip_);
  ag.q_mean = q_sum / batch_;
  ag.actor_loss = -ag.q_mean + actor_reg_ * logit_map.squaredNorm() / (batch_ * a);
  nonfinite_.record(ag.actor_slot, ag.actor_loss, actor_step);
}

void ActorCritic::set_intrinsic_reward(std::unique_ptr<IntrinsicReward> reward) {
  if (!curiosity_) throw std::logic_error("set_intrinsic_reward on an algorithm without curiosity");
  curiosity_ = std::move(reward);
}

float ActorCritic::current_beta() const {
  if (beta_decay_rounds_ <= 0) return beta_;
  const double left = 1.0 - static_cast<double>(updates_) / static_cast<double>(beta_decay_rounds_);
  return static_cast<float>(beta_ * std::max(0.0, left));
}

void ActorCritic::refresh_metrics() {
  metrics_.clear();
  for (int i = 0; i < layout_.n_agents; ++i) {
    const std::string p = "agent" + std::to_string(i) + "/";
    const Agent& ag = agents_[i];
    metrics_.push_back({p + "critic_loss", ag.critic_loss});
    if (dual_critic_) metrics_.push_back({p + "critic_in_loss", ag.critic_in_loss});
    metrics_.push_back({p + "actor_loss", ag.actor_loss});
    metrics_.push_back({p + "q", ag.q_mean});
    if (dual_critic_) metrics_.push_back({p + "q_in", ag.q_in_mean});
  }
  if (curiosity_) curiosity_->append_metrics(metrics_);
  nonfinite_.append_metrics(metrics_, false);
  NonFiniteCounter::append_totals(metrics_, nonfinite());
}

NonFiniteTotals ActorCritic::nonfinite() const {
  NonFiniteTotals t = nonfinite_.totals();
  if (curiosity_) t += curiosity_->nonfinite();
  return t;
}

void ActorCritic::save(proto::LearnerState* out) const {
  out->set_algorithm(name_);
  out->set_updates(updates_);
  out->set_policy_version(actors_.policy().version());
  actors_.save(out);
  for (int i = 0; i < layout_.n_agents; ++i) {
    const Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    save_network(out, p + "critic_ex", ag.ex.params, &ag.ex.adam);
    save_network(out, p + "critic_ex_target", ag.ex.target, nullptr);
    if (dual_critic_) {
      save_network(out, p + "critic_in", ag.in.params, &ag.in.adam);
      save_network(out, p + "critic_in_target", ag.in.target, nullptr);
    }
    save_rng(out->mutable_rngs(), p + "noise", ag.rng);
  }
  if (curiosity_) curiosity_->save(out);
}

void ActorCritic::load(const proto::LearnerState& in) {
  if (in.algorithm() != name_) {
    throw std::runtime_error("checkpoint is of algorithm '" + in.algorithm() + "', this run is '" +
                             name_ + "'");
  }
  actors_.load(in);
  for (int i = 0; i < layout_.n_agents; ++i) {
    Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    load_network(in, p + "critic_ex", ag.ex.params, &ag.ex.adam);
    load_network(in, p + "critic_ex_target", ag.ex.target, nullptr);
    if (dual_critic_) {
      load_network(in, p + "critic_in", ag.in.params, &ag.in.adam);
      load_network(in, p + "critic_in_target", ag.in.target, nullptr);
    }
    load_rng(in.rngs(), p + "noise", ag.rng);
  }
  if (curiosity_) curiosity_->load(in);
  updates_ = in.updates();
  actors_.policy().set_version(in.policy_version());
  refresh_metrics();
}

}  // namespace cimarl
