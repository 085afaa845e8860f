#include "nn/attention_critic.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

namespace cimarl::nn {
namespace {

MlpShape linear_lrelu(int in, int out, float slope) {
  MlpShape s;
  s.input = in;
  s.output = out;
  s.output_activation = Activation::kLeakyRelu;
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

}  // namespace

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
  sa_enc_ = Mlp(linear_lrelu(o + a, h, shape.leaky_slope));
  s_enc_ = Mlp(linear_lrelu(o, h, shape.leaky_slope));
  val_ = Mlp(linear_lrelu(h, h, shape.leaky_slope));
  MlpShape hs;
  hs.input = 2 * h;
  hs.hidden = {h};
  hs.output = a;
  hs.hidden_activation = Activation::kLeakyRelu;
  hs.leaky_slope = shape.leaky_slope;
  head_ = Mlp(hs);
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
  auto mats = [&](std::vector<Matrix>& v, int count, int rows) {
    v.assign(count, Matrix::Zero(rows, b));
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
  ws.q = Matrix::Zero(b, n);
  mats(ws.tmp, n, h);
  mats(ws.dq_all, n, a);
  mats(ws.dsel, n, h);
  mats(ws.dkey, n, h);
  mats(ws.dval, n, h);
  mats(ws.de, n, h);
  mats(ws.ds, n, h);
  mats(ws.gxsa, n, o + a);
  mats(ws.gxs, n, o);
  ws.shared_grad.assign(n, Params(shared_end(), 0.0f));
  return ws;
}

void AttentionCritic::forward_encode(const float* params, const float* obs, const float* act, int j,
                                     Workspace& ws) const {
  const int o = shape_.obs_dim, a = shape_.act_dim, h = shape_.hidden, b = ws.batch;
  Matrix& x = ws.xsa[j];
  x.topLeftCorner(o, b) = ConstMatMap(obs, o, b);
  x.block(o, 0, a, b) = ConstMatMap(act, a, b);
  // xsa has leading dimension o + a and max_batch columns: its first b columns are dense.
  sa_enc_.forward(params + sa_encoder_offset(j), x.data(), b, ws.sa_ws[j]);
  s_enc_.forward(params + state_encoder_offset(j), obs, b, ws.s_ws[j]);
  const ConstMatMap e = ws.sa_ws[j].output(), s = ws.s_ws[j].output();
  const ConstMatMap wk(params + key_offset(), h, h), ws_sel(params + selector_offset(), h, h);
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
    Matrix& l = ws.logits[i * n + j];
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
  Matrix& hin = ws.hin[i];
  hin.topLeftCorner(h, b) = ws.s_ws[i].output();
  hin.block(h, 0, h, b).setZero();
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    const ConstMatMap v = ws.val_ws[j].output();
    const Matrix& w = ws.weights[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      hin.block(h + hk * d, 0, d, b).array() +=
          v.middleRows(hk * d, d).array().rowwise() * w.row(hk).head(b).array();
    }
  }
  head_.forward(params + head_offset(i), hin.data(), b, ws.head_ws[i]);
  const ConstMatMap q_all = ws.head_ws[i].output();
  const ConstMatMap ai(act, a, b);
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
  const ConstMatMap ai(act, a, b);
  const Eigen::Map<const Eigen::RowVectorXf> gq(grad_q, b);
  // Q_i = q_all . a_i: dq_all = a_i * dQ, da_i = q_all * dQ.
  ws.dq_all[i].leftCols(b) = ai.array().rowwise() * gq.array();
  if (grad_act != nullptr) {
    MatMap(grad_act, a, b) = q_all(ws, i).array().rowwise() * gq.array();
  }
  head_.backward(params + head_offset(i), ws.hin[i].data(), ws.dq_all[i].data(), ws.head_ws[i],
                 grad_params != nullptr ? grad_params + head_offset(i) : nullptr,
                 ws.dhin[i].data());
  // dL/dw_kij = du_ki . val_kj, then the softmax backward and the logit penalty.
  const Matrix& dhin = ws.dhin[i];
  for (int j = 0; j < n; ++j) {
    if (j == i) continue;
    ws.tmp[i].leftCols(b) = dhin.block(h, 0, h, b).cwiseProduct(ws.val_ws[j].output());
    Matrix& dw = ws.dlogits[i * n + j];  // holds dL/dw until the softmax backward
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
    const Matrix& dl = ws.dlogits[i * n + j];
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
    const Matrix& dl = ws.dlogits[i * n + j];
    const Matrix& w = ws.weights[i * n + j];
    for (int hk = 0; hk < k; ++hk) {
      ws.dkey[j].block(hk * d, 0, d, b).array() +=
          ws.sel[i].block(hk * d, 0, d, b).array().rowwise() * dl.row(hk).head(b).array();
      ws.dval[j].block(hk * d, 0, d, b).array() +=
          ws.dhin[i].block(h + hk * d, 0, d, b).array().rowwise() * w.row(hk).head(b).array();
    }
  }
  const ConstMatMap e = ws.sa_ws[j].output(), s = ws.s_ws[j].output();
  const ConstMatMap wk(params + key_offset(), h, h), wsel(params + selector_offset(), h, h);
  float* shared = nullptr;
  if (grad_params != nullptr) {
    Params& sg = ws.shared_grad[j];
    std::fill(sg.begin(), sg.end(), 0.0f);
    MatMap(sg.data() + key_offset(), h, h).noalias() += ws.dkey[j].leftCols(b) * e.transpose();
    MatMap(sg.data() + selector_offset(), h, h).noalias() += ws.dsel[j].leftCols(b) * s.transpose();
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
    MatMap(grad_obs, o, b) = ws.gxsa[j].topLeftCorner(o, b) + ws.gxs[j].leftCols(b);
    if (grad_act != nullptr) MatMap(grad_act, a, b) += ws.gxsa[j].block(o, 0, a, b);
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
      MatMap(grad_params, count, 1) += ConstMatMap(ws.shared_grad[j].data(), count, 1);
    }
  }
}

}  // namespace cimarl::nn
