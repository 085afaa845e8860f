// Adam against two steps worked out by hand, gradient-norm clipping, Polyak averaging.
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "nn/optim.h"

namespace cimarl::nn {
namespace {

TEST(AdamTest, FirstTwoStepsMatchHandComputation) {
  // lr 0.01, beta1 0.9, beta2 0.999, eps 1e-8 (the defaults).
  Adam adam(3, AdamOptions{});
  std::vector<float> p = {1.0f, -2.0f, 0.5f};
  const std::vector<float> g1 = {0.1f, -0.2f, 0.0f};
  const std::vector<float> g2 = {0.3f, 0.1f, -0.5f};

  // Step 1: m = 0.1 g, v = 0.001 g^2, so mhat = g, vhat = g^2 and the step is
  // lr * g / (|g| + eps): 0.01 * 0.1 / (0.1 + 1e-8) = 0.009999999; a zero gradient moves
  // nothing (0 / eps).
  adam.step(p.data(), g1.data());
  EXPECT_EQ(adam.steps(), 1);
  EXPECT_NEAR(p[0], 0.990000001, 1e-6);
  EXPECT_NEAR(p[1], -1.9900000005, 1e-6);
  EXPECT_EQ(p[2], 0.5f);
  EXPECT_NEAR(adam.first_moment()[0], 0.01, 2e-5 * 0.01);  // float betas: 1 - 0.9f != 0.1
  EXPECT_NEAR(adam.second_moment()[1], 4e-5, 2e-5 * 4e-5);

  // Step 2, element 0: m = 0.9 * 0.01 + 0.1 * 0.3 = 0.039,
  // v = 0.999 * 1e-5 + 0.001 * 0.09 = 9.999e-5; bias corrections 1 - 0.9^2 = 0.19 and
  // 1 - 0.999^2 = 0.001999: mhat = 0.20526316, vhat = 0.05002001, sqrt(vhat) = 0.22365153,
  // step = 0.01 * 0.20526316 / 0.22365153 = 0.00917781, p = 0.990000001 - 0.00917781.
  // Element 1: m = -0.008, v = 4.996e-5: step = 0.01 * (-0.0421053) / 0.1580902 = -0.0026634.
  // Element 2: m = -0.05, v = 2.5e-4: step = 0.01 * (-0.2631579) / 0.3536418 = -0.0074414.
  adam.step(p.data(), g2.data());
  EXPECT_EQ(adam.steps(), 2);
  EXPECT_NEAR(p[0], 0.9808221902, 1e-6);
  EXPECT_NEAR(p[1], -1.9873366303, 1e-6);
  EXPECT_NEAR(p[2], 0.5074413680, 1e-6);
  EXPECT_NEAR(adam.first_moment()[0], 0.039, 2e-5 * 0.039);
  EXPECT_NEAR(adam.second_moment()[0], 9.999e-5, 2e-5 * 9.999e-5);
}

// A non-finite gradient is refused before anything is touched: parameters, moments and the
// step count stay as they were, and the next finite step continues the same trajectory.
TEST(AdamTest, RefusesANonFiniteGradientLeavingEverythingAsItWas) {
  for (const float bad : {std::nanf(""), INFINITY, -INFINITY}) {
    Adam adam(3, AdamOptions{}), reference(3, AdamOptions{});
    std::vector<float> p = {1.0f, -2.0f, 0.5f}, q = p;
    const std::vector<float> g = {0.1f, -0.2f, 0.3f};
    EXPECT_EQ(adam.step(p.data(), g.data()), StepOutcome::kApplied);
    reference.step(q.data(), g.data());
    const std::vector<float> before = p;
    const Params m = adam.first_moment(), v = adam.second_moment();
    const std::vector<float> poisoned = {0.1f, bad, 0.3f};
    EXPECT_EQ(adam.step(p.data(), poisoned.data()), StepOutcome::kNonFiniteGradient);
    EXPECT_EQ(p, before);
    EXPECT_EQ(adam.first_moment(), m);
    EXPECT_EQ(adam.second_moment(), v);
    EXPECT_EQ(adam.steps(), 1);
    adam.step(p.data(), g.data());
    reference.step(q.data(), g.data());
    EXPECT_EQ(p, q);
  }
}

// A step whose result would not be finite (a learning rate that overflows a float, or
// parameters at the edge of the range) is refused the same way.
TEST(AdamTest, RefusesAStepThatWouldMakeWeightsNonFinite) {
  AdamOptions huge;
  huge.lr = 3e38f;  // lr / (1 - beta1) overflows
  Adam adam(2, huge);
  std::vector<float> p = {1.0f, -1.0f};
  const std::vector<float> g = {0.5f, 0.5f};
  EXPECT_EQ(adam.step(p.data(), g.data()), StepOutcome::kNonFiniteWeights);
  EXPECT_EQ(p, (std::vector<float>{1.0f, -1.0f}));
  EXPECT_EQ(adam.steps(), 0);
  EXPECT_EQ(adam.first_moment(), (Params{0.0f, 0.0f}));

  AdamOptions large;
  large.lr = 1e37f;  // a first step of lr: -3.4e38 - 1e37 is below -FLT_MAX
  Adam edge(1, large);
  std::vector<float> at_edge = {-3.4e38f};
  const std::vector<float> up = {1.0f};
  EXPECT_EQ(edge.step(at_edge.data(), up.data()), StepOutcome::kNonFiniteWeights);
  EXPECT_EQ(at_edge[0], -3.4e38f);
  EXPECT_EQ(edge.second_moment()[0], 0.0f);
  EXPECT_STREQ(step_outcome_name(StepOutcome::kNonFiniteWeights), "non-finite weights");
}

TEST(AdamTest, SetStateResumesTheSameTrajectory) {
  AdamOptions options;
  options.lr = 0.05f;
  Adam a(2, options), b(2, options);
  std::vector<float> pa = {0.3f, -0.7f}, pb;
  const std::vector<float> g = {0.2f, 0.4f};
  a.step(pa.data(), g.data());
  pb = pa;
  b.set_state(a.steps(), a.first_moment(), a.second_moment());
  a.step(pa.data(), g.data());
  b.step(pb.data(), g.data());
  EXPECT_EQ(pa, pb);
  EXPECT_EQ(b.steps(), 2);
  EXPECT_THROW(b.set_state(1, {0.0f}, {0.0f, 0.0f}), std::invalid_argument);
}

TEST(ClipGradNormTest, ScalesOnlyAboveTheMaximum) {
  std::vector<float> g = {3.0f, 4.0f};
  EXPECT_FLOAT_EQ(clip_grad_norm(g.data(), 2, 10.0f), 5.0f);
  EXPECT_EQ(g, (std::vector<float>{3.0f, 4.0f}));

  // coef = 0.5 / (5 + 1e-6)
  EXPECT_FLOAT_EQ(clip_grad_norm(g.data(), 2, 0.5f), 5.0f);
  EXPECT_FLOAT_EQ(g[0], 3.0f * 0.5f / (5.0f + 1e-6f));
  EXPECT_FLOAT_EQ(g[1], 4.0f * 0.5f / (5.0f + 1e-6f));
  EXPECT_NEAR(std::hypot(g[0], g[1]), 0.5, 1e-6);

  std::vector<float> zero = {0.0f, 0.0f, 0.0f};
  EXPECT_EQ(clip_grad_norm(zero.data(), 3, 0.5f), 0.0f);
  EXPECT_EQ(zero, (std::vector<float>{0.0f, 0.0f, 0.0f}));
}

TEST(PolyakUpdateTest, MovesTargetTowardSourceByTau) {
  std::vector<float> target = {1.0f, 2.0f, -4.0f};
  const std::vector<float> source = {3.0f, 6.0f, 0.0f};
  polyak_update(target.data(), source.data(), 3, 0.25f);
  EXPECT_EQ(target, (std::vector<float>{1.5f, 3.0f, -3.0f}));
  polyak_update(target.data(), source.data(), 3, 1.0f);
  EXPECT_EQ(target, source);
  polyak_update(target.data(), std::vector<float>(3, 9.0f).data(), 3, 0.0f);
  EXPECT_EQ(target, source);
}

}  // namespace
}  // namespace cimarl::nn
