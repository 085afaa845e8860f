// MAAC (its attention critic's own tests: tests/nn/attention_critic_test.cc): the policy loss
// gradient, every config field for what it says, learning a constant reward, checkpoints,
// determinism and acting.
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

// ------------------------------------------------------------ double helpers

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
  cfg.mutable_maac()->set_hidden(64);  // as configs/maac_*.pbtxt: as wide as the actors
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
  EXPECT_EQ(maac->critic().shape().hidden, 64);  // maac.hidden
  EXPECT_EQ(maac->critic().shape().heads, 4);
  EXPECT_FLOAT_EQ(maac->gamma(), 0.95f);
  auto bad = maac_cfg();
  bad.mutable_maac()->set_heads(3);  // 64 is not a multiple of 3
  EXPECT_THROW(Maac(bad, kLayout), std::invalid_argument);
}

// A config means what it says: the critic's width is maac.hidden whatever network.hidden is,
// train.* is used as written, and the removed maac.own_defaults = true is refused by name.
TEST(Maac, EveryFieldMeansWhatItSays) {
  auto cfg = maac_cfg();
  cfg.mutable_maac()->set_hidden(32);
  cfg.mutable_network()->set_hidden(16);
  cfg.mutable_train()->set_gamma(0.9f);
  cfg.mutable_train()->set_tau(0.02f);
  Maac algo(cfg, kLayout);
  EXPECT_EQ(algo.critic().shape().hidden, 32);
  EXPECT_EQ(algo.policy().shape().hidden, 16);
  EXPECT_FLOAT_EQ(algo.gamma(), 0.9f);
  EXPECT_FLOAT_EQ(algo.tau(), 0.02f);
  auto generic = maac_cfg();
  generic.clear_maac();  // the generic defaults of config.proto, not MAAC's own set
  Maac plain(generic, kLayout);
  EXPECT_EQ(plain.critic().shape().hidden, 128);
  EXPECT_FLOAT_EQ(plain.gamma(), 0.95f);
  EXPECT_FLOAT_EQ(plain.tau(), 0.01f);
  auto own = maac_cfg();
  own.mutable_maac()->set_own_defaults(true);
  try {
    Maac refused(own, kLayout);
    ADD_FAILURE() << "maac.own_defaults = true accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("maac.own_defaults"), std::string::npos) << e.what();
  }
}

// maac.critic_grad_clip and maac.critic_weight_decay act on the critic: from the same start
// and batches, each changes the critic's parameters (Adam's first step is blind to a uniform
// gradient scale, so three rounds), while the pre-clip gradient norm of the first is the same.
TEST(Maac, CriticClipAndWeightDecayAreTheCriticsOwn) {
  auto clipped = maac_cfg();
  clipped.mutable_maac()->set_critic_grad_clip(1e-3f);
  auto decayed = maac_cfg();
  decayed.mutable_maac()->set_critic_weight_decay(0.5f);
  Maac a(maac_cfg(), kLayout), b(clipped, kLayout), c(decayed, kLayout);
  ASSERT_EQ(a.critic_params(), b.critic_params());
  ASSERT_EQ(a.critic_params(), c.critic_params());
  const auto grad_norm = [](const Algorithm& algo) {
    for (const Metric& m : algo.metrics()) {
      if (m.name == "critic/grad_norm") return m.value;
    }
    return std::nan("");
  };
  Rng ra(8), rb(8), rc(8);
  for (int r = 0; r < 3; ++r) {
    run_round(a, ra);
    run_round(b, rb);
    run_round(c, rc);
    if (r == 0) {
      EXPECT_DOUBLE_EQ(grad_norm(a), grad_norm(b));
      EXPECT_GT(grad_norm(a), 1e-2) << "the clip of 1e-3 would not bind";
    }
  }
  EXPECT_NE(a.critic_params(), b.critic_params());
  EXPECT_NE(a.critic_params(), c.critic_params());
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

}  // namespace
}  // namespace cimarl
