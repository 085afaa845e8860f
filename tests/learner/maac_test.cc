// MAAC: the attention critic against a double-precision reference (forward, and central
// finite differences of every parameter group and of the inputs), the policy loss gradient,
// attention weights, learning a constant reward, checkpoints, determinism and acting.
#include "learner/maac.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "driver/trainer.h"
#include "learner/evaluate.h"
#include "nn/functions.h"
#include "tests/support/transition_rows.h"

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
RefResult reference(const AttentionCritic& critic, const Doubles& p,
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
  AttentionCriticShape shape;
  int batch = 5;
  nn::Params params;
  std::vector<std::vector<float>> obs, act;
  std::vector<float> grad_q;
  std::vector<const float*> obs_ptr, act_ptr;
};

CriticCase make_case(const AttentionCritic& critic, int batch, uint64_t seed) {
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
  for (const auto& x : v) out.emplace_back(x.begin(), x.end());
  return out;
}

AttentionCriticShape small_shape() {
  AttentionCriticShape s;
  s.n_agents = 3;
  s.obs_dim = 4;
  s.act_dim = 3;
  s.hidden = 8;
  s.heads = 2;
  s.leaky_slope = 0.1f;  // larger than the default so that a wrong slope shows
  return s;
}

TEST(AttentionCritic, ForwardMatchesTheDoubleReference) {
  const AttentionCritic critic(small_shape());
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
  AttentionCriticShape s = small_shape();
  s.n_agents = 4;
  const AttentionCritic critic(s);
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
  const AttentionCritic critic(small_shape());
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
  const AttentionCritic critic(small_shape());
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

// ------------------------------------------------------------ policy loss

// The actor (ReLU MLP) in double.
Doubles actor_logits(const nn::MlpShape& s, const Doubles& p, const Doubles& x, int batch,
                     double* min_abs_pre) {
  Doubles out;
  for (int b = 0; b < batch; ++b) {
    Doubles v(x.begin() + b * s.input, x.begin() + (b + 1) * s.input);
    for (int l = 0; l < s.num_layers(); ++l) {
      v = dense(p.data() + s.weight_offset(l), p.data() + s.bias_offset(l), s.layer_in(l),
                s.layer_out(l), v);
      if (l + 1 < s.num_layers()) {
        for (double& z : v) {
          *min_abs_pre = std::min(*min_abs_pre, std::abs(z));
          z = std::max(z, 0.0);
        }
      }
    }
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

double log_softmax(const double* z, int dim, int k) {
  double m = *std::max_element(z, z + dim), s = 0;
  for (int a = 0; a < dim; ++a) s += std::exp(z[a] - m);
  return z[k] - m - std::log(s);
}

TEST(MaacPolicyLoss, CoefficientsAndActorGradientMatchTheReference) {
  PolicyShape ps{1, 6, 5, 16, 2, ActionMode::kCategorical};
  PolicySet policy(ps, 1);
  Rng rng(21);
  policy.init(rng);
  const nn::Mlp& actor = policy.actor();
  const int batch = 7, a = 5;
  const float alpha = 0.1f, reg = 0.1f;
  std::vector<float> obs(6 * batch), q_all(a * batch), onehot(a * batch, 0.0f);
  for (auto& v : obs) v = static_cast<float>(rng.uniform(-1, 1));
  for (auto& v : q_all) v = static_cast<float>(rng.uniform(-2, 2));
  std::vector<int> chosen(batch);
  for (int b = 0; b < batch; ++b) onehot[b * a + (chosen[b] = static_cast<int>(rng.below(a)))] = 1;

  nn::MlpWorkspace ws(actor.shape(), batch);
  actor.forward(policy.params(), obs.data(), batch, ws);
  const float* logits = ws.output().data();
  std::vector<float> coef(batch), grad_logits(a * batch), grad(actor.num_params(), 0.0f);
  const double q_mean =
      maac_policy_coefficients(logits, onehot.data(), q_all.data(), a, batch, alpha, coef.data());
  const double loss =
      maac_policy_surrogate(logits, onehot.data(), coef.data(), a, batch, reg, grad_logits.data());
  actor.backward(policy.params(), obs.data(), grad_logits.data(), ws, grad.data(), nullptr);

  // Coefficients: alpha log pi(a) - (Q(a) - sum pi Q), in double.
  double q_ref = 0;
  const Doubles z(logits, logits + a * batch);
  for (int b = 0; b < batch; ++b) {
    const double* zb = z.data() + b * a;
    double base = 0;
    for (int k = 0; k < a; ++k) base += std::exp(log_softmax(zb, a, k)) * q_all[b * a + k];
    const double qa = q_all[b * a + chosen[b]];
    q_ref += qa / batch;
    EXPECT_NEAR(coef[b], alpha * log_softmax(zb, a, chosen[b]) - (qa - base), 1e-5);
  }
  EXPECT_NEAR(q_mean, q_ref, 1e-6);

  // Surrogate with the coefficients held constant (they are detached in MAAC's loss).
  Doubles p(policy.params(), policy.params() + actor.num_params());
  const Doubles x(obs.begin(), obs.end());
  auto surrogate = [&](double* min_abs_pre) {
    const Doubles l = actor_logits(actor.shape(), p, x, batch, min_abs_pre);
    double s = 0, sq = 0;
    for (int b = 0; b < batch; ++b) s += log_softmax(l.data() + b * a, a, chosen[b]) * coef[b];
    for (double v : l) sq += v * v;
    return s / batch + reg * sq / (batch * a);
  };
  double kink = INFINITY;
  EXPECT_NEAR(loss, surrogate(&kink), 1e-5);
  ASSERT_GT(kink, 1e-4) << "a ReLU input sits at its kink: change the seed";
  const double eps = 1e-6;
  double norm = 0;
  for (int k = 0; k < actor.num_params(); ++k) {
    const double keep = p[k];
    double unused = INFINITY;
    p[k] = keep + eps;
    const double up = surrogate(&unused);
    p[k] = keep - eps;
    const double down = surrogate(&unused);
    p[k] = keep;
    const double numeric = (up - down) / (2 * eps);
    EXPECT_NEAR(grad[k], numeric, 1e-6 + 1e-3 * std::abs(numeric)) << "actor param " << k;
    norm += numeric * numeric;
  }
  EXPECT_GT(norm, 1e-6);
}

// ------------------------------------------------------------ the algorithm

const TransitionLayout kLayout{3, 18, 5};

config::ExperimentConfig maac_cfg(int threads = 1) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maac");
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_threads(threads);
  return cfg;
}

// Random rows with one-hot actions (as MAAC's rollouts store them).
std::vector<float> batch(int size, Rng& rng, float reward = NAN) {
  std::vector<float> rows(static_cast<size_t>(size) * kLayout.row_width());
  for (int b = 0; b < size; ++b) {
    float* r = rows.data() + b * kLayout.row_width();
    for (int k = 0; k < kLayout.row_width(); ++k) r[k] = static_cast<float>(rng.uniform(-1, 1));
    for (int j = 0; j < 3; ++j) {
      float* act = r + kLayout.act_offset(j);
      std::fill(act, act + 5, 0.0f);
      act[rng.below(5)] = 1.0f;
      if (!std::isnan(reward)) r[kLayout.reward_offset(j)] = reward;
    }
    r[kLayout.terminal_offset()] = 0.0f;
  }
  test_support::clear_agent_flags(kLayout, rows.data(), static_cast<size_t>(size));
  return rows;
}

void run_round(Algorithm& algo, Rng& rng) {
  const std::vector<float> b = batch(algo.batch_size(), rng);
  const float* p = b.data();
  algo.update_round(&p);
}

TEST(Maac, MadeByNameWithItsShapes) {
  auto algo = make_algorithm(maac_cfg(), kLayout);
  EXPECT_EQ(algo->name(), "maac");
  EXPECT_EQ(algo->batches_per_round(), 1);
  EXPECT_EQ(algo->policy().shape().action_mode, ActionMode::kCategorical);
  const auto* maac = dynamic_cast<const Maac*>(algo.get());
  ASSERT_NE(maac, nullptr);
  EXPECT_EQ(maac->critic().shape().hidden, 64);  // shared defaults: network.hidden
  EXPECT_EQ(maac->critic().shape().heads, 4);
  EXPECT_FLOAT_EQ(maac->gamma(), 0.95f);
  auto own = maac_cfg();
  own.mutable_maac()->set_own_defaults(true);
  Maac own_algo(own, kLayout);
  EXPECT_EQ(own_algo.critic().shape().hidden, 128);
  EXPECT_FLOAT_EQ(own_algo.gamma(), 0.99f);
  EXPECT_FLOAT_EQ(own_algo.tau(), 1e-3f);
  auto bad = maac_cfg();
  bad.mutable_maac()->set_heads(3);  // 64 is not a multiple of 3
  EXPECT_THROW(Maac(bad, kLayout), std::invalid_argument);
}

TEST(Maac, CriticLearnsAConstantReward) {
  auto cfg = maac_cfg();
  cfg.mutable_train()->set_gamma(0.0f);
  Maac algo(cfg, kLayout);
  Rng rng(1);
  double first = -1, last = 0;
  for (int r = 0; r < 150; ++r) {
    const std::vector<float> b = batch(64, rng, 2.0f);
    const float* p = b.data();
    algo.update_round(&p);
    ASSERT_EQ(algo.metrics()[0].name, "agent0/critic_loss");
    const double loss = algo.metrics()[0].value;
    if (first < 0) first = loss;
    last = loss;
  }
  EXPECT_LT(last, 0.05 * first);
  for (const Metric& m : algo.metrics()) EXPECT_TRUE(std::isfinite(m.value)) << m.name;
}

TEST(Maac, SaveLoadRoundTripIsExactAndTheNextUpdateIdentical) {
  Maac a(maac_cfg(), kLayout);
  Rng rng(4);
  for (int r = 0; r < 3; ++r) run_round(a, rng);
  proto::LearnerState s1;
  a.save(&s1);
  auto other = maac_cfg();
  other.set_seed(9);
  Maac b(other, kLayout);
  b.load(s1);
  proto::LearnerState s2;
  b.save(&s2);
  EXPECT_EQ(s1.SerializeAsString(), s2.SerializeAsString());
  EXPECT_EQ(b.updates(), 3);
  const std::vector<float> next = batch(64, rng);
  const float* p = next.data();
  a.update_round(&p);
  b.update_round(&p);
  EXPECT_EQ(a.policy().block(), b.policy().block());
  EXPECT_EQ(a.critic_params(), b.critic_params());
  auto wrong = s1;
  wrong.set_algorithm("maddpg");
  EXPECT_THROW(b.load(wrong), std::runtime_error);
}

TEST(Maac, DeterministicForASeedAndIndependentOfThreads) {
  Maac one(maac_cfg(1), kLayout), two(maac_cfg(2), kLayout);
  auto other_seed = maac_cfg(1);
  other_seed.set_seed(2);
  Maac other(other_seed, kLayout);
  EXPECT_NE(one.policy().block(), other.policy().block());
  Rng rng(3);
  for (int r = 0; r < 5; ++r) {
    const std::vector<float> b = batch(64, rng);
    const float* p = b.data();
    one.update_round(&p);
    two.update_round(&p);
  }
  EXPECT_EQ(one.policy().block(), two.policy().block());
  EXPECT_EQ(one.critic_params(), two.critic_params());
  EXPECT_EQ(one.updates(), 5);
  EXPECT_EQ(one.policy().version(), 5u);
}

// The single-process trainer rolls MAAC out with one-hot categorical actions (what the
// critic's gather assumes) and updates it; evaluation runs on its actors.
TEST(Maac, TrainerStoresOneHotActionsAndUpdates) {
  config::ExperimentConfig cfg = maac_cfg();
  cfg.mutable_train()->set_batch_size(128);
  cfg.mutable_train()->set_warmup_transitions(500);
  TrainerOptions opt;
  opt.progress = false;
  opt.write_files = false;
  Trainer t(cfg, opt);
  t.run(40);
  EXPECT_GT(t.algorithm().updates(), 0);
  const TransitionLayout& l = t.replay().layout();
  for (int64_t r = 0; r < t.replay().size(); r += 97) {
    for (int j = 0; j < l.n_agents; ++j) {
      const float* act = t.replay().row(r) + l.act_offset(j);
      EXPECT_EQ(std::count(act, act + l.act_dim, 1.0f), 1);
      EXPECT_EQ(std::count(act, act + l.act_dim, 0.0f), l.act_dim - 1);
    }
  }
  const EvalResult e = evaluate(cfg, t.algorithm().policy().block(), 10, 7);
  EXPECT_TRUE(std::isfinite(e.distance_mean));
}

TEST(PolicySetActionMode, CategoricalActsOneHotAndDefaultStaysSoft) {
  EXPECT_EQ(action_mode_for("maac"), ActionMode::kCategorical);
  EXPECT_EQ(action_mode_for("maddpg"), ActionMode::kGumbelSoftmax);
  PolicyShape cat{2, 6, 5, 16, 2, ActionMode::kCategorical};
  PolicyShape soft{2, 6, 5, 16, 2};
  EXPECT_EQ(soft.action_mode, ActionMode::kGumbelSoftmax);
  PolicySet pc(cat, 200), psoft(soft, 200);
  Rng init(5);
  pc.init(init);
  psoft.block() = pc.block();
  std::vector<float> obs(2 * 200 * 6), act(2 * 200 * 5), logits(2 * 200 * 5);
  for (auto& v : obs) v = static_cast<float>(init.uniform(-1, 1));
  Rng rng(6);
  for (bool explore : {true, false}) {
    pc.act(obs.data(), 200, explore, 1.0f, rng, act.data());
    int differs_from_argmax = 0;
    for (int i = 0; i < 2; ++i) {
      nn::MlpWorkspace ws(pc.actor().shape(), 200);
      pc.actor().forward(pc.params(i), obs.data() + i * 200 * 6, 200, ws);
      for (int b = 0; b < 200; ++b) {
        const float* y = act.data() + (i * 200 + b) * 5;
        const float* z = ws.output().data() + b * 5;
        EXPECT_FLOAT_EQ(std::accumulate(y, y + 5, 0.0f), 1.0f);
        EXPECT_EQ(std::count(y, y + 5, 1.0f), 1);
        differs_from_argmax += (std::max_element(y, y + 5) - y) != (std::max_element(z, z + 5) - z);
      }
    }
    if (explore) {
      EXPECT_GT(differs_from_argmax, 0) << "exploring samples, not only the argmax";
    } else {
      EXPECT_EQ(differs_from_argmax, 0);
    }
  }
  psoft.act(obs.data(), 200, true, 1.0f, rng, act.data());
  EXPECT_LT(std::count(act.begin(), act.end(), 1.0f), 10) << "the default stays soft";
}

}  // namespace
}  // namespace cimarl
