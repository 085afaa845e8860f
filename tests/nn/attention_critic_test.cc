// nn::AttentionCritic (MAAC's critic) against a double-precision reference: the forward
// pass, attention weights, and central finite differences of every parameter group and of
// the inputs; results independent of the thread pool.
#include "nn/attention_critic.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"
#include "common/thread_pool.h"

namespace cimarl {
namespace {

using Doubles = std::vector<double>;

// ------------------------------------------------------------ double reference

double lrelu(double v, double slope) { return v > 0 ? v : slope * v; }

// y = W x (+ b) for one sample; W column-major out x in at w.
Doubles dense(const double* w, const double* b, int in, int out, const Doubles& x) {
  Doubles y(out);
  for (int r = 0; r < out; ++r) {
    double z = b != nullptr ? b[r] : 0.0;
    for (int c = 0; c < in; ++c) z += w[c * out + r] * x[c];
    y[r] = z;
  }
  return y;
}

Doubles lrelu_all(Doubles v, double slope, double* min_abs_pre) {
  for (double& x : v) {
    *min_abs_pre = std::min(*min_abs_pre, std::abs(x));
    x = lrelu(x, slope);
  }
  return v;
}

struct RefResult {
  Doubles q;      // [i * B + b]
  Doubles q_all;  // [(i * B + b) * A + a]
  double penalty = 0;
  double min_abs_pre = INFINITY;  // distance of the closest leaky ReLU input to its kink
};

// The critic evaluated sample by sample in double from the same parameter layout.
// obs[i]: O x B, act[i]: A x B column-major.
RefResult reference(const nn::AttentionCritic& critic, const Doubles& p,
                    const std::vector<Doubles>& obs, const std::vector<Doubles>& act, int batch) {
  const auto& s = critic.shape();
  const int n = s.n_agents, o = s.obs_dim, a = s.act_dim, h = s.hidden, k = s.heads;
  const int d = h / k;
  const double slope = s.leaky_slope;
  RefResult r;
  r.q.assign(static_cast<size_t>(n) * batch, 0);
  r.q_all.assign(static_cast<size_t>(n) * batch * a, 0);
  const auto& hs = critic.head().shape();
  for (int b = 0; b < batch; ++b) {
    std::vector<Doubles> e(n), st(n), key(n), sel(n), val(n);
    for (int j = 0; j < n; ++j) {
      Doubles xsa(o + a), xs(o);
      for (int c = 0; c < o; ++c) xs[c] = xsa[c] = obs[j][b * o + c];
      for (int c = 0; c < a; ++c) xsa[o + c] = act[j][b * a + c];
      const double* pe = p.data() + critic.sa_encoder_offset(j);
      e[j] = lrelu_all(dense(pe, pe + h * (o + a), o + a, h, xsa), slope, &r.min_abs_pre);
      const double* ps = p.data() + critic.state_encoder_offset(j);
      st[j] = lrelu_all(dense(ps, ps + h * o, o, h, xs), slope, &r.min_abs_pre);
      key[j] = dense(p.data() + critic.key_offset(), nullptr, h, h, e[j]);
      sel[j] = dense(p.data() + critic.selector_offset(), nullptr, h, h, st[j]);
      const double* pv = p.data() + critic.value_offset();
      val[j] = lrelu_all(dense(pv, pv + h * h, h, h, e[j]), slope, &r.min_abs_pre);
    }
    for (int i = 0; i < n; ++i) {
      Doubles hin(2 * h, 0.0);
      for (int c = 0; c < h; ++c) hin[c] = st[i][c];
      for (int hk = 0; hk < k; ++hk) {
        Doubles l(n, 0.0);
        double m = -INFINITY;
        for (int j = 0; j < n; ++j) {
          if (j == i) continue;
          for (int c = 0; c < d; ++c) l[j] += sel[i][hk * d + c] * key[j][hk * d + c];
          r.penalty += l[j] * l[j] / (static_cast<double>(batch) * (n - 1));
          m = std::max(m, l[j] / std::sqrt(d));
        }
        double sum = 0;
        Doubles w(n, 0.0);
        for (int j = 0; j < n; ++j) {
          if (j != i) sum += w[j] = std::exp(l[j] / std::sqrt(d) - m);
        }
        for (int j = 0; j < n; ++j) {
          if (j == i) continue;
          for (int c = 0; c < d; ++c) hin[h + hk * d + c] += w[j] / sum * val[j][hk * d + c];
        }
      }
      const double* ph = p.data() + critic.head_offset(i);
      const Doubles z1 =
          lrelu_all(dense(ph + hs.weight_offset(0), ph + hs.bias_offset(0), 2 * h, h, hin), slope,
                    &r.min_abs_pre);
      const Doubles qa = dense(ph + hs.weight_offset(1), ph + hs.bias_offset(1), h, a, z1);
      double q = 0;
      for (int c = 0; c < a; ++c) {
        q += qa[c] * act[i][b * a + c];
        r.q_all[(static_cast<size_t>(i) * batch + b) * a + c] = qa[c];
      }
      r.q[static_cast<size_t>(i) * batch + b] = q;
    }
  }
  return r;
}

// L = sum_{i,b} g_ib Q_ib + reg * penalty.
double reference_loss(const RefResult& r, const Doubles& g, double reg) {
  double l = reg * r.penalty;
  for (size_t k = 0; k < g.size(); ++k) l += g[k] * r.q[k];
  return l;
}

struct CriticCase {
  nn::AttentionCriticShape shape;
  int batch = 5;
  nn::Params params;
  std::vector<std::vector<float>> obs, act;
  std::vector<float> grad_q;
  std::vector<const float*> obs_ptr, act_ptr;
};

CriticCase make_case(const nn::AttentionCritic& critic, int batch, uint64_t seed) {
  CriticCase c;
  const auto& s = critic.shape();
  c.shape = s;
  c.batch = batch;
  Rng rng(seed);
  c.params.assign(critic.num_params(), 0.0f);
  critic.init(c.params.data(), rng);
  // Larger key and selector weights so that the attention is far from uniform.
  for (int k = 0; k < critic.value_offset(); ++k) c.params[k] *= 2.0f;
  c.obs.assign(s.n_agents, std::vector<float>(static_cast<size_t>(s.obs_dim) * batch));
  c.act.assign(s.n_agents, std::vector<float>(static_cast<size_t>(s.act_dim) * batch));
  for (auto& v : c.obs) {
    for (auto& x : v) x = static_cast<float>(rng.uniform(-1, 1));
  }
  for (auto& v : c.act) {  // soft actions: Q_i = q_all . a_i is then smooth in a_i
    for (auto& x : v) x = static_cast<float>(rng.uniform(0, 1));
  }
  c.grad_q.resize(static_cast<size_t>(s.n_agents) * batch);
  for (auto& x : c.grad_q) x = static_cast<float>(rng.uniform(-1, 1));
  for (int i = 0; i < s.n_agents; ++i) {
    c.obs_ptr.push_back(c.obs[i].data());
    c.act_ptr.push_back(c.act[i].data());
  }
  return c;
}

std::vector<Doubles> to_doubles(const std::vector<std::vector<float>>& v) {
  std::vector<Doubles> out;
  out.reserve(v.size());

  for (const auto& x : v) out.emplace_back(x.begin(), x.end());
  return out;
}

nn::AttentionCriticShape small_shape() {
  nn::AttentionCriticShape s;
  s.n_agents = 3;
  s.obs_dim = 4;
  s.act_dim = 3;
  s.hidden = 8;
  s.heads = 2;
  s.leaky_slope = 0.1f;  // larger than the default so that a wrong slope shows
  return s;
}

TEST(AttentionCritic, ForwardMatchesTheDoubleReference) {
  const nn::AttentionCritic critic(small_shape());
  CriticCase c = make_case(critic, 6, 11);
  auto ws = critic.make_workspace(8);
  critic.forward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.batch, ws, nullptr);
  const RefResult r = reference(critic, Doubles(c.params.begin(), c.params.end()),
                                to_doubles(c.obs), to_doubles(c.act), c.batch);
  for (int i = 0; i < 3; ++i) {
    for (int b = 0; b < c.batch; ++b) {
      EXPECT_NEAR(ws.q(b, i), r.q[i * c.batch + b], 1e-4 * (1 + std::abs(r.q[i * c.batch + b])));
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(critic.q_all(ws, i)(a, b), r.q_all[(i * c.batch + b) * 3 + a], 1e-4);
      }
    }
  }
  EXPECT_NEAR(critic.attention_logit_penalty(ws), r.penalty, 1e-4 * r.penalty);
}

TEST(AttentionCritic, AttentionWeightsSumToOneOverTheOtherAgents) {
  nn::AttentionCriticShape s = small_shape();
  s.n_agents = 4;
  const nn::AttentionCritic critic(s);
  CriticCase c = make_case(critic, 7, 12);
  auto ws = critic.make_workspace(7);
  critic.forward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.batch, ws, nullptr);
  double max_w = 0;
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < s.heads; ++k) {
      for (int b = 0; b < c.batch; ++b) {
        double sum = 0;
        for (int j = 0; j < 4; ++j) {
          if (j == i) continue;
          const float w = ws.weights[i * 4 + j](k, b);
          EXPECT_GT(w, 0.0f);
          max_w = std::max(max_w, static_cast<double>(w));
          sum += w;
        }
        EXPECT_NEAR(sum, 1.0, 1e-6);
      }
    }
  }
  EXPECT_GT(max_w, 0.4) << "attention should not be uniform (1/3) for these weights";
}

// Every parameter group (shared extractors, per-agent encoders and heads) and the inputs,
// without the attention-logit penalty (the Q path alone: the penalty's gradient would
// dominate the extractors') and with it.
void check_critic_gradients(float reg, uint64_t seed) {
  const nn::AttentionCritic critic(small_shape());
  const int n = 3, o = 4, a = 3;
  CriticCase c = make_case(critic, 5, seed);
  auto ws = critic.make_workspace(5);
  critic.forward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.batch, ws, nullptr);
  std::vector<float> grad(critic.num_params(), 0.0f);
  std::vector<std::vector<float>> gobs(n, std::vector<float>(o * c.batch)),
      gact(n, std::vector<float>(a * c.batch));
  std::vector<float*> gobs_ptr, gact_ptr;
  for (int i = 0; i < n; ++i) {
    gobs_ptr.push_back(gobs[i].data());
    gact_ptr.push_back(gact[i].data());
  }
  critic.backward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.grad_q.data(), reg, ws,
                  nullptr, grad.data(), gobs_ptr.data(), gact_ptr.data());

  Doubles p(c.params.begin(), c.params.end());
  std::vector<Doubles> obs = to_doubles(c.obs), act = to_doubles(c.act);
  const Doubles g(c.grad_q.begin(), c.grad_q.end());
  const RefResult r0 = reference(critic, p, obs, act, c.batch);
  ASSERT_GT(r0.min_abs_pre, 1e-4) << "a leaky ReLU input sits at its kink: change the seed";
  const double eps = 1e-6;
  auto fd = [&](double& x) {
    const double keep = x;
    x = keep + eps;
    const double up = reference_loss(reference(critic, p, obs, act, c.batch), g, reg);
    x = keep - eps;
    const double down = reference_loss(reference(critic, p, obs, act, c.batch), g, reg);
    x = keep;
    return (up - down) / (2 * eps);
  };
  // Float analytic against double numeric: absolute 1e-5 plus 1e-3 relative. The tolerance
  // is well below every group's typical entry (checked below), so a wrong term shows.
  auto check = [&](double numeric, float analytic, const std::string& what) {
    EXPECT_NEAR(analytic, numeric, 1e-5 + 1e-3 * std::abs(numeric)) << what;
  };
  struct Group {
    std::string name;
    int begin, end;
  };
  std::vector<Group> groups = {{"key", critic.key_offset(), critic.selector_offset()},
                               {"selector", critic.selector_offset(), critic.value_offset()},
                               {"value", critic.value_offset(), critic.sa_encoder_offset(0)}};
  for (int i = 0; i < n; ++i) {
    const std::string s = std::to_string(i);
    groups.push_back(
        {"sa_encoder" + s, critic.sa_encoder_offset(i), critic.sa_encoder_offset(i + 1)});
    groups.push_back(
        {"state_encoder" + s, critic.state_encoder_offset(i), critic.state_encoder_offset(i + 1)});
    groups.push_back({"head" + s, critic.head_offset(i), critic.head_offset(i + 1)});
  }
  ASSERT_EQ(groups.back().end, critic.num_params());
  for (const Group& gr : groups) {
    double sq = 0;
    for (int k = gr.begin; k < gr.end; ++k) {
      check(fd(p[k]), grad[k], gr.name + "[" + std::to_string(k - gr.begin) + "]");
      sq += static_cast<double>(grad[k]) * grad[k];
    }
    EXPECT_GT(std::sqrt(sq / (gr.end - gr.begin)), 1e-4) << gr.name << ": gradient too small "
                                                         << "for the check to mean much";
  }
  for (int i = 0; i < n; ++i) {
    for (size_t k = 0; k < obs[i].size(); ++k) {
      check(fd(obs[i][k]), gobs[i][k], "obs" + std::to_string(i));
    }
    for (size_t k = 0; k < act[i].size(); ++k) {
      check(fd(act[i][k]), gact[i][k], "act" + std::to_string(i));
    }
  }
}

TEST(AttentionCritic, GradientsMatchFiniteDifferencesWithoutPenalty) {
  check_critic_gradients(0.0f, 13);
}

TEST(AttentionCritic, GradientsMatchFiniteDifferencesWithPenalty) {
  check_critic_gradients(0.05f, 15);
}

TEST(AttentionCritic, ThreadPoolGivesIdenticalGradients) {
  const nn::AttentionCritic critic(small_shape());
  CriticCase c = make_case(critic, 9, 14);
  ThreadPool pool(2);
  std::vector<float> g1(critic.num_params(), 0.0f), g2(critic.num_params(), 0.0f);
  auto ws = critic.make_workspace(9);
  critic.forward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.batch, ws, nullptr);
  critic.backward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.grad_q.data(), 1e-3f, ws,
                  nullptr, g1.data(), nullptr, nullptr);
  critic.forward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.batch, ws, &pool);
  critic.backward(c.params.data(), c.obs_ptr.data(), c.act_ptr.data(), c.grad_q.data(), 1e-3f, ws,
                  &pool, g2.data(), nullptr, nullptr);
  EXPECT_EQ(g1, g2);
}

}  // namespace
}  // namespace cimarl
