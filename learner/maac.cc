#include "learner/maac.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/random_streams.h"
#include "learner/agent_rows.h"
#include "learner/curiosity.h"
#include "learner/state_io.h"
#include "nn/functions.h"

namespace cimarl {
namespace {

// log softmax(z)[k] for one column.
double log_softmax_at(const float* z, int dim, int k, double* max_out = nullptr,
                      double* lse_out = nullptr) {
  double m = z[0];
  for (int a = 1; a < dim; ++a) m = std::max(m, static_cast<double>(z[a]));
  double s = 0;
  for (int a = 0; a < dim; ++a) s += std::exp(z[a] - m);
  const double lse = m + std::log(s);
  if (max_out != nullptr) *max_out = m;
  if (lse_out != nullptr) *lse_out = lse;
  return z[k] - lse;
}

int argmax(const float* v, int dim) { return static_cast<int>(std::max_element(v, v + dim) - v); }

}  // namespace

// ---------------------------------------------------------------- policy loss

double maac_policy_coefficients(const float* logits, const float* actions, const float* q_all,
                                int act_dim, int batch, float alpha, float* coef) {
  double q_sum = 0;
  for (int c = 0; c < batch; ++c) {
    const float* z = logits + static_cast<size_t>(c) * act_dim;
    const float* q = q_all + static_cast<size_t>(c) * act_dim;
    const int k = argmax(actions + static_cast<size_t>(c) * act_dim, act_dim);
    double lse = 0;
    const double logp = log_softmax_at(z, act_dim, k, nullptr, &lse);
    double baseline = 0;
    for (int a = 0; a < act_dim; ++a) baseline += std::exp(z[a] - lse) * q[a];
    coef[c] = static_cast<float>(alpha * logp - (q[k] - baseline));
    q_sum += q[k];
  }
  return q_sum / batch;
}

double maac_policy_surrogate(const float* logits, const float* actions, const float* coef,
                             int act_dim, int batch, float reg, float* grad_logits) {
  double loss = 0, sq = 0;
  const float inv_b = 1.0f / static_cast<float>(batch);
  const float reg_scale = 2.0f * reg / (static_cast<float>(batch) * act_dim);
  for (int c = 0; c < batch; ++c) {
    const float* z = logits + static_cast<size_t>(c) * act_dim;
    const int k = argmax(actions + static_cast<size_t>(c) * act_dim, act_dim);
    double lse = 0;
    loss += log_softmax_at(z, act_dim, k, nullptr, &lse) * coef[c];
    for (int a = 0; a < act_dim; ++a) sq += static_cast<double>(z[a]) * z[a];
    if (grad_logits != nullptr) {
      float* g = grad_logits + static_cast<size_t>(c) * act_dim;
      for (int a = 0; a < act_dim; ++a) {
        const float p = static_cast<float>(std::exp(z[a] - lse));
        g[a] = coef[c] * inv_b * ((a == k ? 1.0f : 0.0f) - p) + reg_scale * z[a];
      }
    }
  }
  return loss / batch + reg * sq / (static_cast<double>(batch) * act_dim);
}

// ---------------------------------------------------------------- Maac

Maac::Maac(const config::ExperimentConfig& cfg, const TransitionLayout& layout)
    : name_(cfg.algorithm()), layout_(layout), batch_(cfg.train().batch_size()) {
  const int n = layout.n_agents, o = layout.obs_dim, a = layout.act_dim;
  const auto& t = cfg.train();
  const auto& m = cfg.maac();
  if (m.own_defaults()) {
    // The field used to replace train.* by MAAC's own values whatever the config said.
    throw std::invalid_argument(
        "field maac.own_defaults = true: no longer supported; a config states MAAC's own "
        "values in train.* and maac.* (configs/maac_simple_spread_own.pbtxt)");
  }
  if (m.reward_scale() <= 0) throw std::invalid_argument("maac.reward_scale must be > 0");
  alpha_ = 1.0f / m.reward_scale();
  gamma_ = t.gamma();
  tau_ = t.tau();
  actor_clip_ = t.grad_clip();
  actor_reg_ = t.actor_reg();
  critic_clip_ = m.critic_grad_clip();
  weight_decay_ = m.critic_weight_decay();
  nn::AttentionCriticShape cs;
  cs.n_agents = n;
  cs.obs_dim = o;
  cs.act_dim = a;
  cs.hidden = m.hidden();
  cs.heads = m.heads();
  critic_ = nn::AttentionCritic(cs);

  PolicyShape ps{n, o, a, cfg.network().hidden(), cfg.network().layers(), ActionMode::kCategorical};
  const uint64_t seed = cfg.seed();
  Rng init = Rng::derive(seed, streams::kActorInit);
  actors_ = ActorSet(ps, t.actor_lr(), init);
  nn::AdamOptions critic_opt;
  critic_opt.lr = t.critic_lr();
  start_critic(ex_, init, critic_opt, "critic");
  target_ws_ = critic_.make_workspace(batch_);
  grad_q_.assign(static_cast<size_t>(n) * batch_, 0.0f);
  active_.assign(static_cast<size_t>(n) * batch_, 1.0f);
  n_active_.assign(n, batch_);

  const nn::Mlp& actor = actors_.net();
  agents_.resize(n);
  for (int i = 0; i < n; ++i) {
    Agent& ag = agents_[i];
    ag.rng = Rng::derive(seed, streams::agent(static_cast<uint64_t>(i)));
    ag.actor_slot = nonfinite_.add("agent" + std::to_string(i) + "/actor");
    ag.obs.resize(o, batch_);
    ag.next_obs.resize(o, batch_);
    ag.act.resize(a, batch_);
    ag.next_act.resize(a, batch_);
    ag.pol_act.resize(a, batch_);
    ag.grad_logits.resize(a, batch_);
    ag.next_logp.resize(batch_);
    ag.noise.resize(static_cast<size_t>(a) * batch_);
    ag.coef.resize(batch_);
    ag.actor_ws = nn::MlpWorkspace(actor.shape(), batch_);
    ag.target_actor_ws = nn::MlpWorkspace(actor.shape(), batch_);
    obs_ptr_.push_back(ag.obs.data());
    act_ptr_.push_back(ag.act.data());
    next_obs_ptr_.push_back(ag.next_obs.data());
    next_act_ptr_.push_back(ag.next_act.data());
    pol_act_ptr_.push_back(ag.pol_act.data());
  }
  if (name_ == "cimaac" || cfg.curiosity().enabled()) {
    dual_critic_ = cfg.curiosity().dual_critic();
    beta_ = cfg.curiosity().beta();
    // Own streams: actors and Q_ex start as MAAC's with the same seed.
    Rng init_in = Rng::derive(seed, streams::kIntrinsicInit);
    if (dual_critic_) {
      start_critic(in_, init_in, critic_opt, "critic_in");
      for (Agent& ag : agents_) ag.q_total.resize(a, batch_);
    }
    Rng rnd_init = Rng::derive(seed, streams::kRndInit);
    curiosity_ = std::make_unique<Curiosity>(cfg.curiosity(), layout, batch_, rnd_init);
  }
  pool_ = std::make_unique<ThreadPool>(std::min(t.threads(), n));
  refresh_metrics();
}

Maac::~Maac() = default;

void Maac::start_critic(RoleCritic& c, Rng& init, const nn::AdamOptions& options,
                        const std::string& name) {
  nn::Params initial(critic_.num_params(), 0.0f);
  critic_.init(initial.data(), init);
  c.start(std::move(initial), options);
  c.ws = critic_.make_workspace(batch_);
  c.target_y.assign(static_cast<size_t>(layout_.n_agents) * batch_, 0.0f);
  c.loss.assign(layout_.n_agents, 0.0);
  c.nonfinite_slot = nonfinite_.add(name);
}

void Maac::set_intrinsic_reward(std::unique_ptr<IntrinsicReward> reward) {
  if (!curiosity_) throw std::logic_error("set_intrinsic_reward on maac without curiosity");
  curiosity_ = std::move(reward);
}

void Maac::critic_step(RoleCritic& c) {
  const int n = layout_.n_agents, b = batch_;
  critic_.forward(c.params.data(), obs_ptr_.data(), act_ptr_.data(), b, c.ws, pool_.get());
  for (int i = 0; i < n; ++i) {
    const size_t off = static_cast<size_t>(i) * b;
    const float* mask = n_active_[i] < b ? active_.data() + off : nullptr;
    c.loss[i] = nn::masked_mse_loss(c.ws.q.col(i).data(), c.target_y.data() + off, mask,
                                    n_active_[i], b, grad_q_.data() + off);
  }
  c.attention_reg = kAttentionReg * critic_.attention_logit_penalty(c.ws);
  std::fill(c.grad.begin(), c.grad.end(), 0.0f);
  critic_.backward(c.params.data(), obs_ptr_.data(), act_ptr_.data(), grad_q_.data(), kAttentionReg,
                   c.ws, pool_.get(), c.grad.data(), nullptr, nullptr);
  // MAAC's scale_shared_grads: the modules every agent's Q goes through, divided by N.
  const float inv_n = 1.0f / static_cast<float>(n);
  for (int k = 0; k < critic_.shared_end(); ++k) c.grad[k] *= inv_n;
  c.grad_norm = nn::clip_grad_norm(c.grad.data(), critic_.num_params(), critic_clip_);
  if (weight_decay_ > 0) {
    // torch.optim.Adam(weight_decay): g += wd * p inside the step, i.e. after the clip.
    for (int k = 0; k < critic_.num_params(); ++k) c.grad[k] += weight_decay_ * c.params[k];
  }
  double loss = 0;
  for (const double l : c.loss) loss += l;
  nonfinite_.record(c.nonfinite_slot, loss, c.adam.step(c.params.data(), c.grad.data()));
}

void Maac::sample(Agent& ag, const float* logits, float* onehot, float* logp) {
  const int a = layout_.act_dim;
  // Gumbel-max: argmax(z + g) is a sample of softmax(z) (MAAC's categorical_sample).
  nn::fill_uniform_open(ag.rng, a * batch_, ag.noise.data());
  nn::uniform_to_gumbel(ag.noise.data(), a * batch_);
  nn::one_hot_argmax(logits, ag.noise.data(), a, batch_, onehot);
  if (logp == nullptr) return;
  for (int c = 0; c < batch_; ++c) {
    const float* y = onehot + static_cast<size_t>(c) * a;
    const int chosen = static_cast<int>(std::max_element(y, y + a) - y);
    logp[c] = static_cast<float>(log_softmax_at(logits + static_cast<size_t>(c) * a, a, chosen));
  }
}

void Maac::update_round(const float* const* batches) {
  const int n = layout_.n_agents, o = layout_.obs_dim, a = layout_.act_dim;
  const int w = layout_.row_width(), b = batch_;
  const nn::ConstMatMap rows(batches[0], w, b);
  const nn::Mlp& actor = actors_.net();
  // Rows where agent i's own episode was already over take no part in its losses.
  for (int i = 0; i < n; ++i) {
    n_active_[i] =
        active_rows(batches[0], layout_, i, b, active_.data() + static_cast<size_t>(i) * b);
  }

  // Inputs, and next actions sampled from the target policies with their log-probabilities.
  pool_->run(n, [&](int j) {
    Agent& ag = agents_[j];
    ag.obs = rows.middleRows(layout_.obs_offset(j), o);
    ag.act = rows.middleRows(layout_.act_offset(j), a);
    ag.next_obs = rows.middleRows(layout_.next_obs_offset(j), o);
    actor.forward(actors_.target(j), ag.next_obs.data(), b, ag.target_actor_ws);
    sample(ag, ag.target_actor_ws.output().data(), ag.next_act.data(), ag.next_logp.data());
  });

  // Curiosity of the round's one batch, every agent's slot.
  if (curiosity_) {
    slot_batches_.assign(n, batches[0]);
    curiosity_->compute(slot_batches_.data(), *pool_);
  }

  // Critic: y_i = r_i + gamma (1 - done) Q'_i - alpha log pi'_i (as attention_sac.py).
  critic_.forward(ex_.target.data(), next_obs_ptr_.data(), next_act_ptr_.data(), b, target_ws_,
                  pool_.get());
  const auto terminal = rows.row(layout_.terminal_offset());
  for (int i = 0; i < n; ++i) {
    const auto reward = rows.row(layout_.reward_offset(i));
    const auto done = rows.row(layout_.done_offset(i));
    float* y = ex_.target_y.data() + static_cast<size_t>(i) * b;
    // Ablation curiosity.dual_critic = false: one critic on r + r_cur.
    const float* r_cur = curiosity_ && !dual_critic_ ? curiosity_->reward(i) : nullptr;
    for (int c = 0; c < b; ++c) {
      y[c] = reward(c) + gamma_ * ((1.0f - terminal(c)) * (1.0f - done(c))) * target_ws_.q(c, i) -
             alpha_ * agents_[i].next_logp[c] + (r_cur != nullptr ? r_cur[c] : 0.0f);
    }
  }
  if (dual()) {
    // y_in_i = r_cur_i + gamma (1 - done) Q'_in_i(o', a'), same next actions.
    critic_.forward(in_.target.data(), next_obs_ptr_.data(), next_act_ptr_.data(), b, target_ws_,
                    pool_.get());
    for (int i = 0; i < n; ++i) {
      float* y = in_.target_y.data() + static_cast<size_t>(i) * b;
      const float* r_cur = curiosity_->reward(i);
      const auto done = rows.row(layout_.done_offset(i));
      for (int c = 0; c < b; ++c) {
        y[c] = r_cur[c] + gamma_ * ((1.0f - terminal(c)) * (1.0f - done(c))) * target_ws_.q(c, i);
      }
    }
  }
  critic_step(ex_);
  if (dual()) critic_step(in_);

  // Policies: every agent's action sampled from its current policy; the updated critic
  // evaluates all of them (attention_sac.py update_policies).
  pool_->run(n, [&](int i) {
    Agent& ag = agents_[i];
    actor.forward(actors_.params(i), ag.obs.data(), b, ag.actor_ws);
    sample(ag, ag.actor_ws.output().data(), ag.pol_act.data(), nullptr);
  });
  critic_.forward(ex_.params.data(), obs_ptr_.data(), pol_act_ptr_.data(), b, ex_.ws, pool_.get());
  const bool dual = this->dual();
  if (dual) {
    critic_.forward(in_.params.data(), obs_ptr_.data(), pol_act_ptr_.data(), b, in_.ws,
                    pool_.get());
  }
  pool_->run(n, [&](int i) {
    Agent& ag = agents_[i];
    const float* logits = ag.actor_ws.output().data();
    const float* q_all = critic_.q_all(ex_.ws, i).data();
    if (dual) {
      ag.q_total = critic_.q_all(ex_.ws, i) + beta_ * critic_.q_all(in_.ws, i);
      q_all = ag.q_total.data();
      double q_in = 0;
      for (int c = 0; c < b; ++c) q_in += in_.ws.q(c, i);
      ag.q_in_mean = q_in / b;
    }
    ag.q_mean =
        maac_policy_coefficients(logits, ag.pol_act.data(), q_all, a, b, alpha_, ag.coef.data());
    ag.actor_loss = maac_policy_surrogate(logits, ag.pol_act.data(), ag.coef.data(), a, b,
                                          actor_reg_, ag.grad_logits.data());
    double ent = 0;
    for (int c = 0; c < b; ++c) {
      const float* z = logits + static_cast<size_t>(c) * a;
      double lse = 0;
      log_softmax_at(z, a, 0, nullptr, &lse);
      for (int k = 0; k < a; ++k) ent -= std::exp(z[k] - lse) * (z[k] - lse);
    }
    ag.entropy = ent / b;
    if (n_active_[i] == 0) return;  // nothing of this agent in the batch: no step
    nn::mask_columns(ag.grad_logits.data(), a, b,
                     n_active_[i] < b ? active_.data() + static_cast<size_t>(i) * b : nullptr,
                     n_active_[i]);
    nonfinite_.record(
        ag.actor_slot, ag.actor_loss,
        actors_.step(i, ag.obs.data(), ag.grad_logits.data(), ag.actor_ws, actor_clip_));
  });

  nn::polyak_update(ex_.target.data(), ex_.params.data(), critic_.num_params(), tau_);
  if (dual) nn::polyak_update(in_.target.data(), in_.params.data(), critic_.num_params(), tau_);
  actors_.soft_update(tau_);
  ++updates_;
  actors_.policy().set_version(static_cast<uint64_t>(updates_));
  refresh_metrics();
}

void Maac::refresh_metrics() {
  metrics_.clear();
  for (int i = 0; i < layout_.n_agents; ++i) {
    const std::string p = "agent" + std::to_string(i) + "/";
    const Agent& ag = agents_[i];
    metrics_.push_back({p + "critic_loss", ex_.loss[i]});
    if (dual()) metrics_.push_back({p + "critic_in_loss", in_.loss[i]});
    metrics_.push_back({p + "actor_loss", ag.actor_loss});
    metrics_.push_back({p + "q", ag.q_mean});
    if (dual()) metrics_.push_back({p + "q_in", ag.q_in_mean});
    metrics_.push_back({p + "entropy", ag.entropy});
  }
  metrics_.push_back({"critic/attention_reg", ex_.attention_reg});
  metrics_.push_back({"critic/grad_norm", ex_.grad_norm});
  if (dual()) metrics_.push_back({"critic_in/grad_norm", in_.grad_norm});
  if (curiosity_) curiosity_->append_metrics(metrics_);
  nonfinite_.append_metrics(metrics_, false);
  NonFiniteCounter::append_totals(metrics_, nonfinite());
}

NonFiniteTotals Maac::nonfinite() const {
  NonFiniteTotals t = nonfinite_.totals();
  if (curiosity_) t += curiosity_->nonfinite();
  return t;
}

void Maac::save(proto::LearnerState* out) const {
  out->set_algorithm(name_);
  out->set_updates(updates_);
  out->set_policy_version(actors_.policy().version());
  save_network(out, "critic", ex_.params, &ex_.adam);
  save_network(out, "critic_target", ex_.target, nullptr);
  actors_.save(out);
  for (int i = 0; i < layout_.n_agents; ++i) {
    const Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    save_rng(out->mutable_rngs(), p + "noise", ag.rng);
  }
  if (dual()) {
    save_network(out, "critic_in", in_.params, &in_.adam);
    save_network(out, "critic_in_target", in_.target, nullptr);
  }
  if (curiosity_) curiosity_->save(out);
}

void Maac::load(const proto::LearnerState& in) {
  if (in.algorithm() != name_) {
    throw std::runtime_error("checkpoint is of algorithm '" + in.algorithm() + "', this run is '" +
                             name_ + "'");
  }
  load_network(in, "critic", ex_.params, &ex_.adam);
  load_network(in, "critic_target", ex_.target, nullptr);
  actors_.load(in);
  for (int i = 0; i < layout_.n_agents; ++i) {
    Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    load_rng(in.rngs(), p + "noise", ag.rng);
  }
  if (dual()) {
    load_network(in, "critic_in", in_.params, &in_.adam);
    load_network(in, "critic_in_target", in_.target, nullptr);
  }
  if (curiosity_) curiosity_->load(in);
  updates_ = in.updates();
  actors_.policy().set_version(in.policy_version());
  refresh_metrics();
}

}  // namespace cimarl
