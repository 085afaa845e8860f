#include "learner/curiosity.h"
#include "tests/support/transition_rows.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <gtest/gtest.h>

namespace cimarl {
namespace {

TEST(Gcam, WeightsSumToOneAndTheMoreNovelAgentGetsMore) {
  // 3 agents, 2 samples; individual errors agent-major [agent][sample].
  const float global[2] = {2.0f, 0.5f};
  const float individual[6] = {0.1f, 1.0f,   // agent 0
                               0.9f, 1.0f,   // agent 1
                               0.3f, 1.0f};  // agent 2
  float w[3][2], r[3][2];
  for (int i = 0; i < 3; ++i) Curiosity::gcam(global, individual, 3, 2, i, w[i], r[i]);
  for (int b = 0; b < 2; ++b) {
    EXPECT_NEAR(w[0][b] + w[1][b] + w[2][b], 1.0f, 1e-6f);
    // The assigned rewards add up to the global curiosity reward (eq. 2).
    EXPECT_NEAR(r[0][b] + r[1][b] + r[2][b], global[b], 1e-6f);
  }
  EXPECT_GT(w[1][0], w[2][0]);
  EXPECT_GT(w[2][0], w[0][0]);
  // Softmax by hand for sample 0.
  const double z = std::exp(0.1) + std::exp(0.9) + std::exp(0.3);
  EXPECT_NEAR(w[1][0], std::exp(0.9) / z, 1e-6);
  EXPECT_NEAR(r[1][0], 2.0 * std::exp(0.9) / z, 1e-6);
  // Equal novelty: equal shares.
  for (const auto& weights : w) EXPECT_NEAR(weights[1], 1.0f / 3.0f, 1e-6f);
}

TEST(Gcam, LargeErrorsDoNotOverflow) {
  const float global[1] = {1.0f};
  const float individual[2] = {1000.0f, 999.0f};
  float w[1], r[1];
  Curiosity::gcam(global, individual, 2, 1, 0, w, r);
  EXPECT_NEAR(w[0], 1.0 / (1.0 + std::exp(-1.0)), 1e-5);
}

std::vector<float> random_batch(const TransitionLayout& l, int batch, Rng& rng, float shift) {
  std::vector<float> rows(static_cast<size_t>(batch) * l.row_width());
  for (auto& v : rows) v = static_cast<float>(rng.normal()) + shift;
  test_support::clear_agent_flags(l, rows.data(), static_cast<size_t>(batch));
  return rows;
}

TEST(Curiosity, PredictorsLearnSeenDataAndStayCuriousAboutNovelData) {
  config::CuriosityConfig cfg;
  cfg.set_rnd_lr(0.005f);
  const TransitionLayout layout{3, 4, 5};
  const int batch = 64;
  Rng init(1), data(2);
  Curiosity cur(cfg, layout, batch, init);
  EXPECT_EQ(cur.num_models(), 4);
  auto familiar = random_batch(layout, batch, data, 0.0f);
  const float* batches[3] = {familiar.data(), familiar.data(), familiar.data()};
  double first = 0, last = 0;
  for (int round = 0; round < 300; ++round) {
    cur.observe(batches);
    for (int k = 0; k < 3; ++k) cur.compute_errors(k, batches[k]);
    cur.assign();
    double e = 0;
    for (int b = 0; b < batch; ++b) e += cur.raw_errors(0, 0)[b];
    if (round == 0) first = e;
    last = e;
  }
  EXPECT_LT(last, 0.5 * first) << "global predictor did not learn a repeated batch";
  // A batch from elsewhere in observation space surprises the global model more.
  auto novel = random_batch(layout, batch, data, 0.0f);
  for (float& x : novel) x *= 3.0f;
  cur.compute_errors(0, novel.data());
  double e_novel = 0;
  for (int b = 0; b < batch; ++b) e_novel += cur.raw_errors(0, 0)[b];
  EXPECT_GT(e_novel, 2.0 * last);
}

TEST(Curiosity, AssignmentModesShareTheGlobalRewardAsSpecified) {
  const TransitionLayout layout{2, 3, 5};
  const int batch = 16;
  for (auto mode : {config::CuriosityConfig::GCAM, config::CuriosityConfig::UNIFORM,
                    config::CuriosityConfig::INDIVIDUAL}) {
    config::CuriosityConfig cfg;
    cfg.set_assignment(mode);
    cfg.set_normalize_errors(false);
    Rng init(4), data(5);
    Curiosity cur(cfg, layout, batch, init);
    auto b0 = random_batch(layout, batch, data, 0.0f);
    auto b1 = random_batch(layout, batch, data, 0.0f);
    const float* batches[2] = {b0.data(), b1.data()};
    cur.observe(batches);
    cur.compute_errors(0, batches[0]);
    cur.compute_errors(1, batches[1]);
    cur.assign();
    for (int b = 0; b < batch; ++b) {
      const float g = cur.raw_errors(0, 0)[b];
      const float e0 = cur.raw_errors(0, 1)[b], e1 = cur.raw_errors(0, 2)[b];
      const float r = cur.curiosity_reward(0)[b];
      if (mode == config::CuriosityConfig::GCAM) {
        EXPECT_NEAR(r, g * std::exp(e0) / (std::exp(e0) + std::exp(e1)), 1e-4f * (1 + g));
      } else if (mode == config::CuriosityConfig::UNIFORM) {
        EXPECT_NEAR(r, g / 2, 1e-5f * (1 + g));
      } else {
        EXPECT_NEAR(r, e0, 1e-5f * (1 + e0));
      }
    }
  }
}

TEST(Curiosity, RawRewardKeepsTheNormalisedSoftmaxButPaysRawErrors) {
  const TransitionLayout layout{2, 3, 5};
  const int batch = 16;
  for (auto mode : {config::CuriosityConfig::GCAM, config::CuriosityConfig::INDIVIDUAL}) {
    config::CuriosityConfig normalised, raw;
    normalised.set_assignment(mode);
    normalised.set_normalized_reward(true);
    raw.set_assignment(mode);
    raw.set_normalized_reward(false);
    Rng init_a(4), init_b(4), data(5);
    Curiosity a(normalised, layout, batch, init_a), b(raw, layout, batch, init_b);
    auto b0 = random_batch(layout, batch, data, 0.0f);
    auto b1 = random_batch(layout, batch, data, 0.0f);
    const float* batches[2] = {b0.data(), b1.data()};
    for (Curiosity* c : {&a, &b}) {
      c->observe(batches);
      c->compute_errors(0, batches[0]);
      c->compute_errors(1, batches[1]);
      c->assign();
    }
    // Same models and errors; the normalised reward is the raw one times one constant (the
    // inverse running std of the model that pays), so the softmax weights are the same.
    const float c = a.curiosity_reward(0)[0] / b.curiosity_reward(0)[0];
    EXPECT_GT(std::abs(c - 1.0f), 1e-3f);
    for (int k = 0; k < batch; ++k) {
      ASSERT_EQ(a.raw_errors(0, 0)[k], b.raw_errors(0, 0)[k]);
      const float g = b.raw_errors(0, 0)[k], e0 = b.raw_errors(0, 1)[k];
      const float r_raw = b.curiosity_reward(0)[k];
      EXPECT_NEAR(a.curiosity_reward(0)[k], c * r_raw, 1e-5f * (1 + c * r_raw)) << k;
      if (mode == config::CuriosityConfig::GCAM) {
        EXPECT_GT(r_raw, 0.0f);
        EXPECT_LT(r_raw, g);  // P_0 * r_int with 0 < P_0 < 1
      } else {
        EXPECT_NEAR(r_raw, e0, 1e-6f * (1 + e0));
      }
    }
  }
}

// The defaults of docs/spec/algorithms.md: the softmax sees each model's errors over its running
// std, the reward pays the raw global error; GCAM's sharpness metrics are those of that softmax.
TEST(Curiosity, DefaultSoftmaxSeesNormalisedErrorsAndTheRewardPaysRawOnes) {
  const TransitionLayout layout{3, 4, 5};
  const int batch = 32;
  config::CuriosityConfig cfg;
  ASSERT_FALSE(cfg.normalized_reward());
  ASSERT_TRUE(cfg.normalize_errors());
  cfg.set_intrinsic_scale(0.5f);
  Rng init(8), data(9);
  Curiosity cur(cfg, layout, batch, init);
  std::vector<std::vector<float>> rows;
  const float* batches[3];
  for (int k = 0; k < 3; ++k) {
    rows.push_back(random_batch(layout, batch, data, 0.3f * k));
    batches[k] = rows.back().data();
  }
  ThreadPool pool(1);
  cur.compute(batches, pool);
  double max_p = 0, entropy = 0;
  for (int k = 0; k < 3; ++k) {
    for (int b = 0; b < batch; ++b) {
      double z = 0, p[3];
      for (int j = 0; j < 3; ++j) {
        z += p[j] = std::exp(cur.raw_errors(k, 1 + j)[b] / cur.error_std(1 + j));
      }
      for (double& v : p) v /= z;
      EXPECT_NEAR(cur.weights(k)[b], p[k], 1e-5) << k << " " << b;
      EXPECT_NEAR(cur.curiosity_reward(k)[b], 0.5 * p[k] * cur.raw_errors(k, 0)[b],
                  1e-5 * (1 + cur.raw_errors(k, 0)[b]));
      max_p += std::max({p[0], p[1], p[2]});
      for (double v : p) entropy -= v * std::log(v);
    }
  }
  // Normalising changes every error by a factor away from 1 by far more than the
  // tolerances above, so paying normalised errors, or a softmax on raw ones, would fail.
  for (int m = 0; m < cur.num_models(); ++m) EXPECT_GT(std::abs(cur.error_std(m) - 1.0), 1e-3) << m;
  std::vector<Metric> m;
  cur.append_metrics(m);
  auto metric = [&](const std::string& name) {
    for (const auto& x : m) {
      if (x.name == name) return x.value;
    }
    ADD_FAILURE() << "no metric " << name;
    return 0.0;
  };
  EXPECT_NEAR(metric("intrinsic/gcam_max_p"), max_p / (3 * batch), 1e-6);
  EXPECT_NEAR(metric("intrinsic/gcam_entropy"), entropy / (3 * batch), 1e-6);
  EXPECT_GE(metric("intrinsic/gcam_max_p"), 1.0 / 3 - 1e-9);
  EXPECT_LE(metric("intrinsic/gcam_entropy"), std::log(3.0) + 1e-9);
}

// RND reference init: orthogonal weights, zero biases, target and predictor independent;
// the target's output then varies with its input (contrast for novelty).
TEST(Curiosity, RndNetworksStartOrthogonalAndIndependent) {
  const TransitionLayout layout{2, 6, 5};
  config::CuriosityConfig cfg;
  Rng init(10);
  Curiosity cur(cfg, layout, 8, init);
  for (int m = 0; m < cur.num_models(); ++m) {
    const nn::MlpShape& s = cur.net(m).shape();
    const float* t = cur.target_params(m).data();
    const float* p = cur.predictor_params(m).data();
    bool differ = false;
    for (int l = 0; l < s.num_layers(); ++l) {
      const int rows = s.layer_out(l), cols = s.layer_in(l);
      const nn::ConstMatMap w(t + s.weight_offset(l), rows, cols);
      const double gain2 = l == s.num_layers() - 1 ? 1.0 : 2.0;
      const nn::Matrix gram =
          rows >= cols ? nn::Matrix(w.transpose() * w) : nn::Matrix(w * w.transpose());
      const nn::Matrix expect = gain2 * nn::Matrix::Identity(gram.rows(), gram.cols());
      EXPECT_LT((gram - expect).cwiseAbs().maxCoeff(), 1e-4) << "model " << m << " layer " << l;
      for (int i = 0; i < rows; ++i) EXPECT_EQ(t[s.bias_offset(l) + i], 0.0f);
      for (int i = 0; i < rows * cols; ++i) {
        differ = differ || t[s.weight_offset(l) + i] != p[s.weight_offset(l) + i];
      }
    }
    EXPECT_TRUE(differ) << "model " << m;
  }
}

TEST(Curiosity, InputNormaliserFreezesAfterTheConfiguredSampleCount) {
  config::CuriosityConfig cfg;
  cfg.set_normalizer_samples(100);  // two rounds of 2 batches x 32 samples reach it
  const TransitionLayout layout{2, 3, 5};
  Rng init(6), data(7);
  Curiosity cur(cfg, layout, 32, init);
  auto run_round = [&](float shift) {
    auto b0 = random_batch(layout, 32, data, shift), b1 = random_batch(layout, 32, data, shift);
    const float* batches[2] = {b0.data(), b1.data()};
    cur.observe(batches);
    cur.compute_errors(0, batches[0]);
    cur.compute_errors(1, batches[1]);
    cur.assign();
  };
  run_round(0.0f);
  run_round(0.0f);
  proto::LearnerState before;
  cur.save(&before);
  run_round(50.0f);  // data far away: a live normaliser would move its mean towards 50
  proto::LearnerState after;
  cur.save(&after);
  ASSERT_EQ(before.stats_size(), after.stats_size());
  for (int i = 0; i < before.stats_size(); ++i) {
    if (before.stats(i).name().find("/input") == std::string::npos) continue;
    EXPECT_EQ(before.stats(i).mean(0), after.stats(i).mean(0)) << before.stats(i).name();
    EXPECT_LT(std::abs(after.stats(i).mean(0)), 1.0) << before.stats(i).name();
  }
}

}  // namespace
}  // namespace cimarl
