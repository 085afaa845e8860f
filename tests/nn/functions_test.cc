// softmax, gumbel_softmax, softmax_backward, mse_loss and column_l2_distance: values
// against double references, gradients against central finite differences, and the
// statistics of Gumbel-softmax samples.
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"
#include "nn/functions.h"

namespace cimarl::nn {
namespace {

using Doubles = std::vector<double>;
using Floats = std::vector<float>;

Floats normal_floats(size_t n, Rng& rng, double scale = 1.0) {
  Floats v(n);
  for (auto& f : v) f = static_cast<float>(scale * rng.normal());
  return v;
}

Doubles reference_softmax(const Doubles& z, int dim, int batch, double temperature) {
  Doubles y(z.size());
  for (int j = 0; j < batch; ++j) {
    double max = -INFINITY, sum = 0.0;
    for (int i = 0; i < dim; ++i) max = std::max(max, z[j * dim + i]);
    for (int i = 0; i < dim; ++i) sum += std::exp((z[j * dim + i] - max) / temperature);
    for (int i = 0; i < dim; ++i) {
      y[j * dim + i] = std::exp((z[j * dim + i] - max) / temperature) / sum;
    }
  }
  return y;
}

// Central differences of a double function of x, one coordinate at a time.
Doubles numeric_gradient(const std::function<double(const Doubles&)>& f, Doubles x, double h) {
  Doubles g(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double saved = x[i];
    x[i] = saved + h;
    const double up = f(x);
    x[i] = saved - h;
    const double down = f(x);
    x[i] = saved;
    g[i] = (up - down) / (2.0 * h);
  }
  return g;
}

TEST(SoftmaxTest, MatchesReferenceAndIsStableForLargeLogits) {
  Rng rng(1);
  const int dim = 5, batch = 7;
  Floats x = normal_floats(dim * batch, rng, 3.0);
  x[0] = 1000.0f;  // exp(1000) overflows unless the maximum is subtracted
  x[dim] = -1000.0f;
  Floats y(x.size());
  softmax(x.data(), dim, batch, y.data());
  const Doubles ref = reference_softmax(Doubles(x.begin(), x.end()), dim, batch, 1.0);
  for (size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], ref[i], 1e-6) << i;
  EXPECT_FLOAT_EQ(y[0], 1.0f);
  // In place gives the same values.
  Floats z = x;
  softmax(z.data(), dim, batch, z.data());
  EXPECT_EQ(z, y);
}

TEST(SoftmaxBackwardTest, MatchesFiniteDifferencesWithTemperature) {
  for (const float temperature : {1.0f, 0.5f, 2.5f}) {
    SCOPED_TRACE(temperature);
    Rng rng(2);
    const int dim = 5, batch = 4;
    const Floats z = normal_floats(dim * batch, rng, 2.0);
    const Floats r = normal_floats(dim * batch, rng);
    Floats scaled = z;
    for (auto& v : scaled) v /= temperature;
    Floats y(z.size()), grad_z(z.size());
    softmax(scaled.data(), dim, batch, y.data());
    softmax_backward(y.data(), r.data(), dim, batch, temperature, grad_z.data());
    // L = <r, softmax(z / T)>
    auto loss = [&](const Doubles& zz) {
      const Doubles s = reference_softmax(zz, dim, batch, temperature);
      double l = 0.0;
      for (size_t i = 0; i < s.size(); ++i) l += r[i] * s[i];
      return l;
    };
    const Doubles numeric = numeric_gradient(loss, Doubles(z.begin(), z.end()), 1e-6);
    for (size_t i = 0; i < z.size(); ++i) {
      EXPECT_NEAR(grad_z[i], numeric[i], 1e-6 + 1e-4 * std::abs(numeric[i])) << i;
    }
    // The float functions themselves, differenced with a coarse step.
    Floats zz = z;
    for (size_t i = 0; i < z.size(); ++i) {
      auto float_loss = [&] {
        Floats s(z.size()), sc = zz;
        for (auto& v : sc) v /= temperature;
        softmax(sc.data(), dim, batch, s.data());
        double l = 0.0;
        for (size_t k = 0; k < s.size(); ++k) l += r[k] * s[k];
        return l;
      };
      const float saved = zz[i];
      zz[i] = saved + 1e-2f;
      const double up = float_loss();
      zz[i] = saved - 1e-2f;
      const double down = float_loss();
      zz[i] = saved;
      EXPECT_NEAR(grad_z[i], (up - down) / 2e-2, 1e-3 + 1e-2 * std::abs(grad_z[i])) << i;
    }
  }
}

TEST(GumbelSoftmaxTest, SamplesAreDistributionsAndDeterministicPerSeed) {
  const int dim = 5, batch = 64;
  Rng rng(3);
  const Floats logits = normal_floats(dim * batch, rng);
  Floats a(logits.size()), b(logits.size()), c(logits.size());
  Rng r1(7), r2(7), r3(8);
  gumbel_softmax(logits.data(), dim, batch, 1.0f, r1, a.data());
  gumbel_softmax(logits.data(), dim, batch, 1.0f, r2, b.data());
  gumbel_softmax(logits.data(), dim, batch, 1.0f, r3, c.data());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (int j = 0; j < batch; ++j) {
    double sum = 0.0;
    for (int i = 0; i < dim; ++i) {
      EXPECT_GE(a[j * dim + i], 0.0f);
      EXPECT_LE(a[j * dim + i], 1.0f);
      sum += a[j * dim + i];
    }
    EXPECT_NEAR(sum, 1.0, 1e-5) << "column " << j;
  }
}

TEST(GumbelSoftmaxTest, NoiseIsDrawnColumnAfterColumn) {
  const int dim = 4, batch = 3;
  const float temperature = 0.8f;
  Rng rng(4);
  const Floats logits = normal_floats(dim * batch, rng);
  Rng sampler(9), replay(9);
  Floats y(logits.size());
  gumbel_softmax(logits.data(), dim, batch, temperature, sampler, y.data());
  Doubles z(logits.size());
  for (size_t i = 0; i < z.size(); ++i) {
    const double u = replay.uniform_open_float();
    z[i] = logits[i] - std::log(-std::log(u));
  }
  const Doubles ref = reference_softmax(z, dim, batch, temperature);
  // float logs of noise up to 16.6 in size: a few 1e-6 absolute.
  for (size_t i = 0; i < y.size(); ++i) EXPECT_NEAR(y[i], ref[i], 1e-5) << i;
  EXPECT_EQ(sampler.next_u64(), replay.next_u64());  // the same number of draws
}

TEST(GumbelSoftmaxTest, ArgmaxFrequenciesMatchSoftmaxProbabilities) {
  const int dim = 5, batch = 200000;
  const float column[dim] = {1.0f, 0.0f, -1.0f, 0.5f, 2.0f};
  Floats logits(static_cast<size_t>(dim) * batch);
  for (int j = 0; j < batch; ++j) std::copy_n(column, dim, logits.begin() + j * dim);
  Floats probs(dim);
  softmax(column, dim, 1, probs.data());
  for (const float temperature : {1.0f, 0.5f}) {
    SCOPED_TRACE(temperature);
    Rng rng(5);
    Floats y(logits.size());
    gumbel_softmax(logits.data(), dim, batch, temperature, rng, y.data());
    std::vector<int> count(dim, 0);
    Doubles mean(dim, 0.0);
    for (int j = 0; j < batch; ++j) {
      const float* s = y.data() + j * dim;
      ++count[std::max_element(s, s + dim) - s];
      for (int i = 0; i < dim; ++i) mean[i] += s[i] / batch;
    }
    for (int i = 0; i < dim; ++i) {
      // Gumbel-max: argmax(logits + g) ~ softmax(logits); sigma <= 0.0012 at this size.
      EXPECT_NEAR(static_cast<double>(count[i]) / batch, probs[i], 0.006) << "action " << i;
    }
    // The soft samples are smoother than the argmax but favour the same action.
    EXPECT_EQ(std::max_element(mean.begin(), mean.end()) - mean.begin(), 4);
  }
}

TEST(MseLossTest, ValueAndGradient) {
  const Floats pred = {1.0f, 2.0f, -1.0f, 0.5f};
  const Floats target = {0.0f, 2.5f, 1.0f, 0.5f};
  Floats grad(4);
  // (1 + 0.25 + 4 + 0) / 4 = 1.3125; grad = 2 (p - t) / 4.
  EXPECT_FLOAT_EQ(mse_loss(pred.data(), target.data(), 4, grad.data()), 1.3125f);
  EXPECT_EQ(grad, (Floats{0.5f, -0.25f, -1.0f, 0.0f}));
  EXPECT_FLOAT_EQ(mse_loss(pred.data(), target.data(), 4, nullptr), 1.3125f);

  Rng rng(6);
  const int n = 33;
  const Floats p = normal_floats(n, rng), t = normal_floats(n, rng);
  Floats g(n);
  mse_loss(p.data(), t.data(), n, g.data());
  auto loss = [&](const Doubles& pp) {
    double l = 0.0;
    for (int i = 0; i < n; ++i) l += (pp[i] - t[i]) * (pp[i] - t[i]);
    return l / n;
  };
  const Doubles numeric = numeric_gradient(loss, Doubles(p.begin(), p.end()), 1e-6);
  Floats pf = p;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(g[i], numeric[i], 1e-7 + 1e-5 * std::abs(numeric[i])) << i;
    const float saved = pf[i];
    pf[i] = saved + 1e-2f;
    const double up = mse_loss(pf.data(), t.data(), n, nullptr);
    pf[i] = saved - 1e-2f;
    const double down = mse_loss(pf.data(), t.data(), n, nullptr);
    pf[i] = saved;
    EXPECT_NEAR(g[i], (up - down) / 2e-2, 1e-4 + 1e-3 * std::abs(g[i])) << i;
  }
  // grad may alias pred.
  Floats alias = p;
  const float l_alias = mse_loss(alias.data(), t.data(), n, alias.data());
  EXPECT_FLOAT_EQ(l_alias, mse_loss(p.data(), t.data(), n, nullptr));
  EXPECT_EQ(alias, g);
}

// The masked loss is mse_loss to the bit when every value counts, and the mean over the
// counted values otherwise; mask_columns leaves an all-active gradient untouched.
TEST(MaskedMseLossTest, AllActiveIsMseLossAndOthersAreLeftOut) {
  Rng rng(9);
  const int n = 37;
  std::vector<float> p(n), t(n), ones(n, 1.0f), mask(n, 1.0f);
  for (int i = 0; i < n; ++i) {
    p[i] = static_cast<float>(rng.normal());
    t[i] = static_cast<float>(rng.normal());
  }
  std::vector<float> g_ref(n), g(n);
  const float ref = mse_loss(p.data(), t.data(), n, g_ref.data());
  EXPECT_EQ(masked_mse_loss(p.data(), t.data(), ones.data(), n, n, g.data()), ref);
  EXPECT_EQ(g, g_ref);
  EXPECT_EQ(masked_mse_loss(p.data(), t.data(), nullptr, n, n, g.data()), ref);
  EXPECT_EQ(g, g_ref);
  // Every third value left out: the mean over the 25 others, no gradient for the 12.
  int active = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    mask[i] = i % 3 == 0 ? 0.0f : 1.0f;
    if (mask[i] != 0.0f) sum += double(p[i] - t[i]) * (p[i] - t[i]), ++active;
  }
  EXPECT_NEAR(masked_mse_loss(p.data(), t.data(), mask.data(), active, n, g.data()), sum / active,
              1e-6);
  for (int i = 0; i < n; ++i) {
    EXPECT_FLOAT_EQ(g[i], mask[i] != 0.0f ? 2.0f * (p[i] - t[i]) / active : 0.0f) << i;
  }
  EXPECT_EQ(masked_mse_loss(p.data(), t.data(), mask.data(), 0, n, g.data()), 0.0f);
  EXPECT_EQ(g, std::vector<float>(n, 0.0f));

  std::vector<float> grad(3 * n), before;
  for (auto& v : grad) v = static_cast<float>(rng.normal());
  before = grad;
  mask_columns(grad.data(), 3, n, ones.data(), n);
  EXPECT_EQ(grad, before);
  mask_columns(grad.data(), 3, n, mask.data(), active);
  for (int b = 0; b < n; ++b) {
    for (int r = 0; r < 3; ++r) {
      const float expect = mask[b] != 0.0f ? before[b * 3 + r] * (float(n) / float(active)) : 0.0f;
      EXPECT_FLOAT_EQ(grad[b * 3 + r], expect);
    }
  }
}

TEST(ColumnL2DistanceTest, ValuesAndMeanBackward) {
  const Floats a = {3.0f, 0.0f, 1.0f, 1.0f, 2.0f, 2.0f};
  const Floats c = {0.0f, 4.0f, 1.0f, 1.0f, 1.0f, 2.0f};
  Floats e(3), grad(6);
  column_l2_distance(a.data(), c.data(), 2, 3, e.data());
  EXPECT_EQ(e, (Floats{5.0f, 0.0f, 1.0f}));
  column_l2_distance_mean_backward(a.data(), c.data(), e.data(), 2, 3, grad.data());
  // (a - c) / (e * batch); the zero-distance column has zero gradient.
  EXPECT_FLOAT_EQ(grad[0], 3.0f / 15.0f);
  EXPECT_FLOAT_EQ(grad[1], -4.0f / 15.0f);
  EXPECT_EQ(grad[2], 0.0f);
  EXPECT_EQ(grad[3], 0.0f);
  EXPECT_FLOAT_EQ(grad[4], 1.0f / 3.0f);
  EXPECT_EQ(grad[5], 0.0f);

  Rng rng(7);
  const int dim = 64, batch = 6;
  const Floats aa = normal_floats(dim * batch, rng), cc = normal_floats(dim * batch, rng);
  Floats ee(batch), g(dim * batch);
  column_l2_distance(aa.data(), cc.data(), dim, batch, ee.data());
  column_l2_distance_mean_backward(aa.data(), cc.data(), ee.data(), dim, batch, g.data());
  auto loss = [&](const Doubles& x) {
    double l = 0.0;
    for (int j = 0; j < batch; ++j) {
      double s = 0.0;
      for (int i = 0; i < dim; ++i) {
        const double d = x[j * dim + i] - cc[j * dim + i];
        s += d * d;
      }
      l += std::sqrt(s);
    }
    return l / batch;
  };
  EXPECT_NEAR(
      loss(Doubles(aa.begin(), aa.end())),
      [&] {
        double m = 0.0;
        for (float v : ee) m += v / batch;
        return m;
      }(),
      1e-5);
  const Doubles numeric = numeric_gradient(loss, Doubles(aa.begin(), aa.end()), 1e-6);
  Floats af = aa;
  for (int i = 0; i < dim * batch; ++i) {
    EXPECT_NEAR(g[i], numeric[i], 1e-7 + 1e-4 * std::abs(numeric[i])) << i;
    // On the float functions with a coarse step (the loss is smooth away from e = 0).
    auto float_loss = [&] {
      Floats e2(batch);
      column_l2_distance(af.data(), cc.data(), dim, batch, e2.data());
      double m = 0.0;
      for (float v : e2) m += static_cast<double>(v) / batch;
      return m;
    };
    const float saved = af[i];
    af[i] = saved + 1e-2f;
    const double up = float_loss();
    af[i] = saved - 1e-2f;
    const double down = float_loss();
    af[i] = saved;
    EXPECT_NEAR(g[i], (up - down) / 2e-2, 2e-4 + 1e-2 * std::abs(g[i])) << i;
  }
}

}  // namespace
}  // namespace cimarl::nn
