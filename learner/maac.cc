#include "learner/maac.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "common/random_streams.h"
#include "learner/agent_rows.h"
#include "learner/curiosity.h"
#include "learner/state_io.h"
#include "nn/functions.h"

namespace cimarl {
namespace {

nn::MlpShape linear_lrelu(int in, int out, float slope) {
  nn::MlpShape s;
  s.input = in;
  s.output = out;
  s.output_activation = nn::Activation::kLeakyRelu;
  s.leaky_slope = slope;
  return s;
}

void run(ThreadPool* pool, int n, const std::function<void(int)>& fn) {
  if (pool != nullptr) {
    pool->run(n, fn);
  } else {
    for (int i = 0; i < n; ++i) fn(i);
  }
}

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

// ---------------------------------------------------------------- AttentionCritic

AttentionCritic::AttentionCritic(AttentionCriticShape shape) : shape_(shape) {
  const int n = shape.n_agents, o = shape.obs_dim, a = shape.act_dim, h = shape.hidden;
  if (n < 2) throw std::invalid_argument("maac needs at least 2 agents to attend over");
  if (shape.heads <= 0 || h <= 0 || h % shape.heads != 0) {
    throw std::invalid_argument("maac hidden (" + std::to_string(h) +
                                ") must be a positive multiple of heads (" +
                                std::to_string(shape.heads) + ")");
  }
  h2_ = h * h;
  d_ = h / shape.heads;
  sa_enc_ = nn::Mlp(linear_lrelu(o + a, h, shape.leaky_slope));
  s_enc_ = nn::Mlp(linear_lrelu(o, h, shape.leaky_slope));
  val_ = nn::Mlp(linear_lrelu(h, h, shape.leaky_slope));
  nn::MlpShape hs;
  hs.input = 2 * h;
  hs.hidden = {h};
  hs.output = a;
  hs.hidden_activation = nn::Activation::kLeakyRelu;
  hs.leaky_slope = shape.leaky_slope;
  head_ = nn::Mlp(hs);
  num_params_ = head_offset(n);
}

int AttentionCritic::sa_encoder_offset(int i) const {
  return 2 * h2_ + val_.num_params() + i * sa_enc_.num_params();
}
int AttentionCritic::state_encoder_offset(int i) const {
  return sa_encoder_offset(shape_.n_agents) + i * s_enc_.num_params();
}
int AttentionCritic::head_offset(int i) const {
  return state_encoder_offset(shape_.n_agents) + i * head_.num_params();
}

void AttentionCritic::init(float* params, Rng& rng) const {
  const float bound = 1.0f / std::sqrt(static_cast<float>(shape_.hidden));
  for (int k = 0; k < 2 * h2_; ++k) params[k] = static_cast<float>(rng.uniform(-bound, bound));
  val_.init(params + value_offset(), rng);
  for (int i = 0; i < shape_.n_agents; ++i) sa_enc_.init(params + sa_encoder_offset(i), rng);
  for (int i = 0; i < shape_.n_agents; ++i) s_enc_.init(params + state_encoder_offset(i), rng);
  for (int i = 0; i < shape_.n_agents; ++i) head_.init(params + head_offset(i), rng);
}

AttentionCritic::Workspace AttentionCritic::make_workspace(int b) const {
  const int n = shape_.n_agents, o = shape_.obs_dim, a = shape_.act_dim, h = shape_.hidden;
  const int k = shape_.heads;
  Workspace ws;
  auto mats = [&](std::vector<nn::Matrix>& v, int count, int rows) {
    v.assign(count, nn::Matrix::Zero(rows, b));
  };
  mats(ws.xsa, n, o + a);
  for (int i = 0; i < n; ++i) {
    ws.sa_ws.emplace_back(sa_enc_.shape(), b);
    ws.s_ws.emplace_back(s_enc_.shape(), b);
    ws.val_ws.emplace_back(val_.shape(), b);
    ws.head_ws.emplace_back(head_.shape(), b);
  }
  mats(ws.key, n, h);
  mats(ws.sel, n, h);
  mats(ws.logits, n * n, k);
  mats(ws.weights, n * n, k);
  mats(ws.dlogits, n * n, k);
  mats(ws.hin, n, 2 * h);
  mats(ws.dhin, n, 2 * h);
  ws.q = nn::Matrix::Zero(b, n);
  mats(ws.tmp, n, h);
  mats(ws.dq_all, n, a);
  mats(ws.dsel, n, h);
  mats(ws.dkey, n, h);
  mats(ws.dval, n, h);
  mats(ws.de, n, h);
  mats(ws.ds, n, h);
  mats(ws.gxsa, n, o + a);
  mats(ws.gxs, n, o);
  ws.shared_grad.assign(n, nn::Params(shared_end(), 0.0f));
  return ws;
}

void AttentionCritic::forward_encode(const float* params, const float* obs, const float* act, int j,
                                     Workspace& ws) const {
  const int o = shape_.obs_dim, a = shape_.act_dim, h = shape_.hidden, b = ws.batch;
  nn::Matrix& x = ws.xsa[j];
  x.topLeftCorner(o, b) = nn::ConstMatMap(obs, o, b);
  x.block(o, 0, a, b) = nn::ConstMatMap(act, a, b);
  // xsa has leading dimension o + a and max_batch columns: its first b columns are dense.
  sa_enc_.forward(params + sa_encoder_offset(j), x.data(), b, ws.sa_ws[j]);
  s_enc_.forward(params + state_encoder_offset(j), obs, b, ws.s_ws[j]);
  const nn::ConstMatMap e = ws.sa_ws[j].output(), s = ws.s_ws[j].output();
  const nn::ConstMatMap wk(params + key_offset(), h, h), ws_sel(params + selector_offset(), h, h);
  ws.key[j].leftCols(b).noalias() = wk * e;
  ws.sel[j].leftCols(b).noalias() = ws_sel * s;
  val_.forward(params + value_offset(), e.data(), b, ws.val_ws[j]);
}

void AttentionCritic::forward_attend(const float* params, const float* act, int i,
                                     Workspace& ws) const {
  const int n = shape_.n_agents, a = shape_.act_dim, h = shape_.hidden, k = shape_.heads;
  const int b = ws.batch, d = d_;
  const float inv_sqrt_d = 1.0f / std::sqrt(static_cast<float>(d));
  // Logits l_kij = sel_ki . key_kj per head: elementwise products summed over each head's rows.
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    ws.tmp[i].leftCols(b) = ws.sel[i].leftCols(b).cwiseProduct(ws.key[j].leftCols(b));
    nn::Matrix& l = ws.logits[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      l.row(hk).head(b) = ws.tmp[i].block(hk * d, 0, d, b).colwise().sum();
    }
  }
  // Softmax over j != i of l / sqrt(d), per head and sample.
  for (int c = 0; c < b; ++c) {
    for (int hk = 0; hk < k; ++hk) {
      float m = -INFINITY;
      for (int j = 0; j < n; ++j) {
        if (j != i) m = std::max(m, ws.logits[i * n + j](hk, c) * inv_sqrt_d);
      }
      float sum = 0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        const float e = std::exp(ws.logits[i * n + j](hk, c) * inv_sqrt_d - m);
        ws.weights[i * n + j](hk, c) = e;
        sum += e;
      }
      const float inv = 1.0f / sum;
      for (int j = 0; j < n; ++j) {
        if (j != i) ws.weights[i * n + j](hk, c) *= inv;
      }
    }
  }
  // Head input [s_i; u_1i; ...; u_Ki], u_ki = sum_j w_kij val_kj.
  nn::Matrix& hin = ws.hin[i];
  hin.topLeftCorner(h, b) = ws.s_ws[i].output();
  hin.block(h, 0, h, b).setZero();
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    const nn::ConstMatMap v = ws.val_ws[j].output();
    const nn::Matrix& w = ws.weights[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      hin.block(h + hk * d, 0, d, b).array() +=
          v.middleRows(hk * d, d).array().rowwise() * w.row(hk).head(b).array();
    }
  }
  head_.forward(params + head_offset(i), hin.data(), b, ws.head_ws[i]);
  const nn::ConstMatMap q_all = ws.head_ws[i].output();
  const nn::ConstMatMap ai(act, a, b);
  ws.q.col(i).head(b) = q_all.cwiseProduct(ai).colwise().sum().transpose();
}

void AttentionCritic::forward(const float* params, const float* const* obs, const float* const* act,
                              int batch, Workspace& ws, ThreadPool* pool) const {
  ws.batch = batch;
  run(pool, shape_.n_agents, [&](int j) { forward_encode(params, obs[j], act[j], j, ws); });
  run(pool, shape_.n_agents, [&](int i) { forward_attend(params, act[i], i, ws); });
}

double AttentionCritic::attention_logit_penalty(const Workspace& ws) const {
  const int n = shape_.n_agents, b = ws.batch;
  double total = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (j != i) {
        total += ws.logits[i * n + j].leftCols(b).cast<double>().squaredNorm();
      }
    }
  }
  // Per agent and head a mean over b x (n - 1) logits, summed over heads and agents.
  return total / (static_cast<double>(b) * (n - 1));
}

void AttentionCritic::backward_heads(const float* params, const float* act, const float* grad_q,
                                     float reg, int i, Workspace& ws, float* grad_params,
                                     float* grad_act) const {
  const int n = shape_.n_agents, a = shape_.act_dim, h = shape_.hidden, k = shape_.heads;
  const int b = ws.batch, d = d_;
  const float inv_sqrt_d = 1.0f / std::sqrt(static_cast<float>(d));
  const nn::ConstMatMap ai(act, a, b);
  const Eigen::Map<const Eigen::RowVectorXf> gq(grad_q, b);
  // Q_i = q_all . a_i: dq_all = a_i * dQ, da_i = q_all * dQ.
  ws.dq_all[i].leftCols(b) = ai.array().rowwise() * gq.array();
  if (grad_act != nullptr) {
    nn::MatMap(grad_act, a, b) = q_all(ws, i).array().rowwise() * gq.array();
  }
  head_.backward(params + head_offset(i), ws.hin[i].data(), ws.dq_all[i].data(), ws.head_ws[i],
                 grad_params != nullptr ? grad_params + head_offset(i) : nullptr,
                 ws.dhin[i].data());
  // dL/dw_kij = du_ki . val_kj, then the softmax backward and the logit penalty.
  const nn::Matrix& dhin = ws.dhin[i];
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    ws.tmp[i].leftCols(b) = dhin.block(h, 0, h, b).cwiseProduct(ws.val_ws[j].output());
    nn::Matrix& dw = ws.dlogits[i * n + j];  // holds dL/dw until the softmax backward
    for (int hk = 0; hk < k; ++hk) {
      dw.row(hk).head(b) = ws.tmp[i].block(hk * d, 0, d, b).colwise().sum();
    }
  }
  const float reg_scale = 2.0f * reg / (static_cast<float>(b) * (n - 1));
  for (int c = 0; c < b; ++c) {
    for (int hk = 0; hk < k; ++hk) {
      float dot = 0;
      for (int j = 0; j < n; ++j) {
        if (j != i) dot += ws.weights[i * n + j](hk, c) * ws.dlogits[i * n + j](hk, c);
      }
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        float& g = ws.dlogits[i * n + j](hk, c);
        const float w = ws.weights[i * n + j](hk, c);
        g = w * (g - dot) * inv_sqrt_d + reg_scale * ws.logits[i * n + j](hk, c);
      }
    }
  }
  // dsel_ki = sum_j dl_kij key_kj.
  ws.dsel[i].leftCols(b).setZero();
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    const nn::Matrix& dl = ws.dlogits[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      ws.dsel[i].block(hk * d, 0, d, b).array() +=
          ws.key[j].block(hk * d, 0, d, b).array().rowwise() * dl.row(hk).head(b).array();
    }
  }
}

void AttentionCritic::backward_encoders(const float* params, const float* obs, int j, Workspace& ws,
                                        float* grad_params, float* grad_obs,
                                        float* grad_act) const {
  const int n = shape_.n_agents, o = shape_.obs_dim, a = shape_.act_dim, h = shape_.hidden;
  const int k = shape_.heads, b = ws.batch, d = d_;
  // Agent j's keys and values enter every other agent's attention.
  ws.dkey[j].leftCols(b).setZero();
  ws.dval[j].leftCols(b).setZero();
  for (int i = 0; i < n; ++i) {
    if (i == j) continue;
    const nn::Matrix& dl = ws.dlogits[i * n + j];
    const nn::Matrix& w = ws.weights[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      ws.dkey[j].block(hk * d, 0, d, b).array() +=
          ws.sel[i].block(hk * d, 0, d, b).array().rowwise() * dl.row(hk).head(b).array();
      ws.dval[j].block(hk * d, 0, d, b).array() +=
          ws.dhin[i].block(h + hk * d, 0, d, b).array().rowwise() * w.row(hk).head(b).array();
    }
  }
  const nn::ConstMatMap e = ws.sa_ws[j].output(), s = ws.s_ws[j].output();
  const nn::ConstMatMap wk(params + key_offset(), h, h), wsel(params + selector_offset(), h, h);
  float* shared = nullptr;
  if (grad_params != nullptr) {
    nn::Params& sg = ws.shared_grad[j];
    std::fill(sg.begin(), sg.end(), 0.0f);
    nn::MatMap(sg.data() + key_offset(), h, h).noalias() += ws.dkey[j].leftCols(b) * e.transpose();
    nn::MatMap(sg.data() + selector_offset(), h, h).noalias() +=
        ws.dsel[j].leftCols(b) * s.transpose();
    shared = sg.data();
  }
  val_.backward(params + value_offset(), e.data(), ws.dval[j].data(), ws.val_ws[j],
                shared != nullptr ? shared + value_offset() : nullptr, ws.de[j].data());
  ws.de[j].leftCols(b).noalias() += wk.transpose() * ws.dkey[j].leftCols(b);
  ws.ds[j].leftCols(b) = ws.dhin[j].topLeftCorner(h, b);
  ws.ds[j].leftCols(b).noalias() += wsel.transpose() * ws.dsel[j].leftCols(b);
  const bool inputs = grad_obs != nullptr;
  sa_enc_.backward(params + sa_encoder_offset(j), ws.xsa[j].data(), ws.de[j].data(), ws.sa_ws[j],
                   grad_params != nullptr ? grad_params + sa_encoder_offset(j) : nullptr,
                   inputs ? ws.gxsa[j].data() : nullptr);
  s_enc_.backward(params + state_encoder_offset(j), obs, ws.ds[j].data(), ws.s_ws[j],
                  grad_params != nullptr ? grad_params + state_encoder_offset(j) : nullptr,
                  inputs ? ws.gxs[j].data() : nullptr);
  if (inputs) {
    nn::MatMap(grad_obs, o, b) = ws.gxsa[j].topLeftCorner(o, b) + ws.gxs[j].leftCols(b);
    if (grad_act != nullptr) nn::MatMap(grad_act, a, b) += ws.gxsa[j].block(o, 0, a, b);
  }
}

void AttentionCritic::backward(const float* params, const float* const* obs,
                               const float* const* act, const float* grad_q, float reg,
                               Workspace& ws, ThreadPool* pool, float* grad_params,
                               float* const* grad_obs, float* const* grad_act) const {
  const int n = shape_.n_agents, b = ws.batch;
  run(pool, n, [&](int i) {
    backward_heads(params, act[i], grad_q + static_cast<size_t>(i) * b, reg, i, ws, grad_params,
                   grad_act != nullptr ? grad_act[i] : nullptr);
  });
  run(pool, n, [&](int j) {
    backward_encoders(params, obs[j], j, ws, grad_params,
                      grad_obs != nullptr ? grad_obs[j] : nullptr,
                      grad_act != nullptr ? grad_act[j] : nullptr);
  });
  if (grad_params != nullptr) {
    // The shared extractors' gradients, summed in agent order (independent of threads).
    const int count = sa_encoder_offset(0);  // key, selector and value extractors
    for (int j = 0; j < n; ++j) {
      nn::MatMap(grad_params, count, 1) += nn::ConstMatMap(ws.shared_grad[j].data(), count, 1);
    }
  }
}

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
  if (m.reward_scale() <= 0) throw std::invalid_argument("maac.reward_scale must be > 0");
  alpha_ = 1.0f / m.reward_scale();
  float actor_lr, critic_lr;
  int critic_hidden;
  if (m.own_defaults()) {
    gamma_ = 0.99f;
    tau_ = 1e-3f;
    actor_lr = critic_lr = 1e-3f;
    critic_hidden = m.hidden();
    critic_clip_ = 10.0f * n;
    actor_clip_ = 0.5f;
    actor_reg_ = 1e-3f;
    weight_decay_ = 1e-3f;
  } else {
    gamma_ = t.gamma();
    tau_ = t.tau();
    actor_lr = t.actor_lr();
    critic_lr = t.critic_lr();
    critic_hidden = cfg.network().hidden();
    critic_clip_ = actor_clip_ = t.grad_clip();
    actor_reg_ = t.actor_reg();
    weight_decay_ = 0.0f;
  }
  AttentionCriticShape cs;
  cs.n_agents = n;
  cs.obs_dim = o;
  cs.act_dim = a;
  cs.hidden = critic_hidden;
  cs.heads = m.heads();
  critic_ = AttentionCritic(cs);

  PolicyShape ps{n, o, a, cfg.network().hidden(), cfg.network().layers(), ActionMode::kCategorical};
  const uint64_t seed = cfg.seed();
  Rng init = Rng::derive(seed, streams::kActorInit);
  actors_ = ActorSet(ps, actor_lr, init);
  critic_params_.assign(critic_.num_params(), 0.0f);
  critic_.init(critic_params_.data(), init);
  critic_target_ = critic_params_;
  critic_grad_.assign(critic_.num_params(), 0.0f);
  nn::AdamOptions critic_opt;
  critic_opt.lr = critic_lr;
  critic_adam_ = nn::Adam(critic_.num_params(), critic_opt);
  critic_slot_ = nonfinite_.add("critic");
  ws_ = critic_.make_workspace(batch_);
  target_ws_ = critic_.make_workspace(batch_);
  target_y_.assign(static_cast<size_t>(n) * batch_, 0.0f);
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
      critic_in_params_.assign(critic_.num_params(), 0.0f);
      critic_.init(critic_in_params_.data(), init_in);
      critic_in_target_ = critic_in_params_;
      critic_in_adam_ = nn::Adam(critic_.num_params(), critic_opt);
      critic_in_slot_ = nonfinite_.add("critic_in");
      ws_in_ = critic_.make_workspace(batch_);
      target_y_in_.assign(static_cast<size_t>(n) * batch_, 0.0f);
      for (Agent& ag : agents_) ag.q_total.resize(a, batch_);
    }
    Rng rnd_init = Rng::derive(seed, streams::kRndInit);
    curiosity_ = std::make_unique<Curiosity>(cfg.curiosity(), layout, batch_, rnd_init);
  }
  pool_ = std::make_unique<ThreadPool>(std::min(t.threads(), n));
  refresh_metrics();
}

Maac::~Maac() = default;

void Maac::set_intrinsic_reward(std::unique_ptr<IntrinsicReward> reward) {
  if (!curiosity_) throw std::logic_error("set_intrinsic_reward on maac without curiosity");
  curiosity_ = std::move(reward);
}

void Maac::critic_step(nn::Params& params, nn::Adam& adam, const float* y, double Agent::*loss_of,
                       double* attention_reg, double* grad_norm) {
  const int n = layout_.n_agents, b = batch_;
  AttentionCritic::Workspace& ws = &params == &critic_params_ ? ws_ : ws_in_;
  critic_.forward(params.data(), obs_ptr_.data(), act_ptr_.data(), b, ws, pool_.get());
  for (int i = 0; i < n; ++i) {
    const size_t off = static_cast<size_t>(i) * b;
    const float* mask = n_active_[i] < b ? active_.data() + off : nullptr;
    agents_[i].*loss_of = nn::masked_mse_loss(ws.q.col(i).data(), y + off, mask, n_active_[i], b,
                                              grad_q_.data() + off);
  }
  *attention_reg = kAttentionReg * critic_.attention_logit_penalty(ws);
  std::fill(critic_grad_.begin(), critic_grad_.end(), 0.0f);
  critic_.backward(params.data(), obs_ptr_.data(), act_ptr_.data(), grad_q_.data(), kAttentionReg,
                   ws, pool_.get(), critic_grad_.data(), nullptr, nullptr);
  // MAAC's scale_shared_grads: the modules every agent's Q goes through, divided by N.
  const float inv_n = 1.0f / static_cast<float>(n);
  for (int k = 0; k < critic_.shared_end(); ++k) critic_grad_[k] *= inv_n;
  *grad_norm = nn::clip_grad_norm(critic_grad_.data(), critic_.num_params(), critic_clip_);
  if (weight_decay_ > 0) {
    // torch.optim.Adam(weight_decay): g += wd * p inside the step, i.e. after the clip.
    for (int k = 0; k < critic_.num_params(); ++k) critic_grad_[k] += weight_decay_ * params[k];
  }
  double loss = 0;
  for (const Agent& ag : agents_) loss += ag.*loss_of;
  nonfinite_.record(&params == &critic_params_ ? critic_slot_ : critic_in_slot_, loss,
                    adam.step(params.data(), critic_grad_.data()));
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
  critic_.forward(critic_target_.data(), next_obs_ptr_.data(), next_act_ptr_.data(), b, target_ws_,
                  pool_.get());
  const auto terminal = rows.row(layout_.terminal_offset());
  for (int i = 0; i < n; ++i) {
    const auto reward = rows.row(layout_.reward_offset(i));
    const auto done = rows.row(layout_.done_offset(i));
    float* y = target_y_.data() + static_cast<size_t>(i) * b;
    // Ablation curiosity.dual_critic = false: one critic on r + r_cur.
    const float* r_cur = curiosity_ && !dual_critic_ ? curiosity_->reward(i) : nullptr;
    for (int c = 0; c < b; ++c) {
      y[c] = reward(c) + gamma_ * ((1.0f - terminal(c)) * (1.0f - done(c))) * target_ws_.q(c, i) -
             alpha_ * agents_[i].next_logp[c] + (r_cur != nullptr ? r_cur[c] : 0.0f);
    }
  }
  if (curiosity_ && dual_critic_) {
    // y_in_i = r_cur_i + gamma (1 - done) Q'_in_i(o', a'), same next actions.
    critic_.forward(critic_in_target_.data(), next_obs_ptr_.data(), next_act_ptr_.data(), b,
                    target_ws_, pool_.get());
    for (int i = 0; i < n; ++i) {
      float* y = target_y_in_.data() + static_cast<size_t>(i) * b;
      const float* r_cur = curiosity_->reward(i);
      const auto done = rows.row(layout_.done_offset(i));
      for (int c = 0; c < b; ++c) {
        y[c] = r_cur[c] + gamma_ * ((1.0f - terminal(c)) * (1.0f - done(c))) * target_ws_.q(c, i);
      }
    }
  }
  critic_step(critic_params_, critic_adam_, target_y_.data(), &Agent::critic_loss, &attention_reg_,
              &critic_grad_norm_);
  if (curiosity_ && dual_critic_) {
    critic_step(critic_in_params_, critic_in_adam_, target_y_in_.data(), &Agent::critic_in_loss,
                &attention_reg_in_, &critic_in_grad_norm_);
  }

  // Policies: every agent's action sampled from its current policy; the updated critic
  // evaluates all of them (attention_sac.py update_policies).
  pool_->run(n, [&](int i) {
    Agent& ag = agents_[i];
    actor.forward(actors_.params(i), ag.obs.data(), b, ag.actor_ws);
    sample(ag, ag.actor_ws.output().data(), ag.pol_act.data(), nullptr);
  });
  critic_.forward(critic_params_.data(), obs_ptr_.data(), pol_act_ptr_.data(), b, ws_, pool_.get());
  const bool dual = curiosity_ && dual_critic_;
  if (dual) {
    critic_.forward(critic_in_params_.data(), obs_ptr_.data(), pol_act_ptr_.data(), b, ws_in_,
                    pool_.get());
  }
  pool_->run(n, [&](int i) {
    Agent& ag = agents_[i];
    const float* logits = ag.actor_ws.output().data();
    const float* q_all = critic_.q_all(ws_, i).data();
    if (dual) {
      ag.q_total = critic_.q_all(ws_, i) + beta_ * critic_.q_all(ws_in_, i);
      q_all = ag.q_total.data();
      double q_in = 0;
      for (int c = 0; c < b; ++c) q_in += ws_in_.q(c, i);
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

  nn::polyak_update(critic_target_.data(), critic_params_.data(), critic_.num_params(), tau_);
  if (dual) {
    nn::polyak_update(critic_in_target_.data(), critic_in_params_.data(), critic_.num_params(),
                      tau_);
  }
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
    const bool dual = curiosity_ && dual_critic_;
    metrics_.push_back({p + "critic_loss", ag.critic_loss});
    if (dual) metrics_.push_back({p + "critic_in_loss", ag.critic_in_loss});
    metrics_.push_back({p + "actor_loss", ag.actor_loss});
    metrics_.push_back({p + "q", ag.q_mean});
    if (dual) metrics_.push_back({p + "q_in", ag.q_in_mean});
    metrics_.push_back({p + "entropy", ag.entropy});
  }
  metrics_.push_back({"critic/attention_reg", attention_reg_});
  metrics_.push_back({"critic/grad_norm", critic_grad_norm_});
  if (curiosity_ && dual_critic_) metrics_.push_back({"critic_in/grad_norm", critic_in_grad_norm_});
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
  save_network(out, "critic", critic_params_, &critic_adam_);
  save_network(out, "critic_target", critic_target_, nullptr);
  actors_.save(out);
  for (int i = 0; i < layout_.n_agents; ++i) {
    const Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    save_rng(out->mutable_rngs(), p + "noise", ag.rng);
  }
  if (curiosity_ && dual_critic_) {
    save_network(out, "critic_in", critic_in_params_, &critic_in_adam_);
    save_network(out, "critic_in_target", critic_in_target_, nullptr);
  }
  if (curiosity_) curiosity_->save(out);
}

void Maac::load(const proto::LearnerState& in) {
  if (in.algorithm() != name_) {
    throw std::runtime_error("checkpoint is of algorithm '" + in.algorithm() + "', this run is '" +
                             name_ + "'");
  }
  load_network(in, "critic", critic_params_, &critic_adam_);
  load_network(in, "critic_target", critic_target_, nullptr);
  actors_.load(in);
  for (int i = 0; i < layout_.n_agents; ++i) {
    Agent& ag = agents_[i];
    const std::string p = "agent" + std::to_string(i) + "/";
    load_rng(in.rngs(), p + "noise", ag.rng);
  }
  if (curiosity_ && dual_critic_) {
    load_network(in, "critic_in", critic_in_params_, &critic_in_adam_);
    load_network(in, "critic_in_target", critic_in_target_, nullptr);
  }
  if (curiosity_) curiosity_->load(in);
  updates_ = in.updates();
  actors_.policy().set_version(in.policy_version());
  refresh_metrics();
}

}  // namespace cimarl
