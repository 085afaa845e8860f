// Mlp: shape arithmetic, initialisation, forward against a double-precision reference,
// backward against central finite differences, batch-column independence, and the
// composed MADDPG actor gradient (actor -> softmax -> slice of the critic input).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"
#include "nn/functions.h"
#include "nn/mlp.h"

namespace cimarl::nn {
namespace {

using Doubles = std::vector<double>;
using Floats = std::vector<float>;

double activate(double v, Activation act, double slope) {
  switch (act) {
    case Activation::kIdentity:
      return v;
    case Activation::kRelu:
      return v > 0.0 ? v : 0.0;
    case Activation::kLeakyRelu:
      return v > 0.0 ? v : slope * v;
  }
  return v;
}

// The network evaluated in double with naive loops, from the same parameter layout.
// Appends every pre-activation to `pre` when given (to measure the distance to kinks).
Doubles reference_forward(const MlpShape& shape, const Doubles& params, const Doubles& x, int batch,
                          Doubles* pre = nullptr) {
  Doubles in = x;
  for (int l = 0; l < shape.num_layers(); ++l) {
    const int n_in = shape.layer_in(l), n_out = shape.layer_out(l);
    const double* w = params.data() + shape.weight_offset(l);
    const double* b = params.data() + shape.bias_offset(l);
    const Activation act =
        l == shape.num_layers() - 1 ? shape.output_activation : shape.hidden_activation;
    Doubles out(static_cast<size_t>(n_out) * batch);
    for (int j = 0; j < batch; ++j) {
      for (int i = 0; i < n_out; ++i) {
        double z = b[i];
        for (int k = 0; k < n_in; ++k) z += w[k * n_out + i] * in[j * n_in + k];
        if (pre != nullptr) pre->push_back(z);
        out[j * n_out + i] = activate(z, act, shape.leaky_slope);
      }
    }
    in = std::move(out);
  }
  return in;
}

double dot(const Doubles& a, const Doubles& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

Doubles to_doubles(const Floats& v) { return Doubles(v.begin(), v.end()); }

Floats normal_floats(size_t n, Rng& rng, double scale = 1.0) {
  Floats v(n);
  for (auto& f : v) f = static_cast<float>(scale * rng.normal());
  return v;
}

double min_abs(const Doubles& v) {
  double m = INFINITY;
  for (double d : v) m = std::min(m, std::abs(d));
  return m;
}

MlpShape make_shape(int input, std::vector<int> hidden, int output, Activation hidden_act,
                    Activation output_act) {
  MlpShape s;
  s.input = input;
  s.hidden = std::move(hidden);
  s.output = output;
  s.hidden_activation = hidden_act;
  s.output_activation = output_act;
  s.leaky_slope = 0.1f;  // larger than the default so that a wrong slope shows
  return s;
}

TEST(MlpShapeTest, OffsetsFollowTheColumnMajorLayout) {
  const MlpShape s = make_shape(3, {4, 5}, 2, Activation::kRelu, Activation::kIdentity);
  EXPECT_EQ(s.num_layers(), 3);
  EXPECT_EQ(s.weight_offset(0), 0);
  EXPECT_EQ(s.bias_offset(0), 12);
  EXPECT_EQ(s.weight_offset(1), 16);
  EXPECT_EQ(s.bias_offset(1), 36);
  EXPECT_EQ(s.weight_offset(2), 41);
  EXPECT_EQ(s.bias_offset(2), 51);
  EXPECT_EQ(s.num_params(), 53);
  // The agreed shapes: actor 18 -> 64 -> 64 -> 5, critic 69 -> 64 -> 64 -> 1.
  EXPECT_EQ(make_shape(18, {64, 64}, 5, Activation::kRelu, Activation::kIdentity).num_params(),
            18 * 64 + 64 + 64 * 64 + 64 + 64 * 5 + 5);
  EXPECT_EQ(make_shape(69, {64, 64}, 1, Activation::kRelu, Activation::kIdentity).num_params(),
            69 * 64 + 64 + 64 * 64 + 64 + 64 + 1);
}

TEST(MlpShapeTest, ValidateRejectsNonPositiveSizes) {
  EXPECT_THROW(make_shape(0, {4}, 2, Activation::kRelu, Activation::kIdentity).validate(),
               std::invalid_argument);
  EXPECT_THROW(make_shape(3, {4, 0}, 2, Activation::kRelu, Activation::kIdentity).validate(),
               std::invalid_argument);
  EXPECT_THROW(make_shape(3, {4}, 0, Activation::kRelu, Activation::kIdentity).validate(),
               std::invalid_argument);
  EXPECT_THROW(Mlp(make_shape(3, {-1}, 2, Activation::kRelu, Activation::kIdentity)),
               std::invalid_argument);
  EXPECT_NO_THROW(make_shape(3, {}, 2, Activation::kRelu, Activation::kIdentity).validate());
  EXPECT_THROW(MlpWorkspace(make_shape(3, {4}, 2, Activation::kRelu, Activation::kIdentity), 0),
               std::invalid_argument);
}

TEST(MlpInitTest, UniformWithinInverseSqrtFanInAndDeterministic) {
  const Mlp mlp(make_shape(16, {64, 9}, 5, Activation::kRelu, Activation::kIdentity));
  const MlpShape& s = mlp.shape();
  Floats a(mlp.num_params()), b(mlp.num_params()), c(mlp.num_params());
  Rng r1(42), r2(42), r3(43);
  mlp.init(a.data(), r1);
  mlp.init(b.data(), r2);
  mlp.init(c.data(), r3);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (int l = 0; l < s.num_layers(); ++l) {
    const float bound = 1.0f / std::sqrt(static_cast<float>(s.layer_in(l)));
    const int begin = s.weight_offset(l);
    const int end = s.bias_offset(l) + s.layer_out(l);  // weights and biases share the bound
    float lo = INFINITY, hi = -INFINITY;
    double sum = 0.0;
    for (int i = begin; i < end; ++i) {
      EXPECT_LE(std::abs(a[i]), bound) << "layer " << l << " index " << i;
      lo = std::min(lo, a[i]);
      hi = std::max(hi, a[i]);
      sum += a[i];
    }
    const int n = end - begin;
    // The whole interval is used: extremes near the bounds, mean near 0.
    EXPECT_LT(lo, -bound * (1.0f - 20.0f / n)) << "layer " << l;
    EXPECT_GT(hi, bound * (1.0f - 20.0f / n)) << "layer " << l;
    EXPECT_NEAR(sum / n, 0.0, 4.0 * bound / std::sqrt(3.0 * n)) << "layer " << l;
  }
}

// Forward against the double reference, then dL/dparams and dL/dx for L = <R, y> against
// central differences of the reference (double, tight) and of the float network itself.
void check_gradients(const MlpShape& shape, int batch, uint64_t seed) {
  SCOPED_TRACE(testing::Message() << "input " << shape.input << " layers " << shape.num_layers()
                                  << " output " << shape.output << " seed " << seed);
  const Mlp mlp(shape);
  Rng rng(seed);
  Floats params(mlp.num_params());
  mlp.init(params.data(), rng);
  const Floats x = normal_floats(static_cast<size_t>(shape.input) * batch, rng);
  const Floats r = normal_floats(static_cast<size_t>(shape.output) * batch, rng);
  const Doubles params_d = to_doubles(params), x_d = to_doubles(x), r_d = to_doubles(r);

  Doubles pre;
  const Doubles y_ref = reference_forward(shape, params_d, x_d, batch, &pre);
  // Away from kinks: a perturbation of 1e-6 (double) cannot flip an activation.
  ASSERT_GT(min_abs(pre), 1e-4);

  MlpWorkspace ws(shape, batch + 3);
  mlp.forward(params.data(), x.data(), batch, ws);
  ASSERT_EQ(ws.batch(), batch);
  ASSERT_EQ(ws.output().rows(), shape.output);
  ASSERT_EQ(ws.output().cols(), batch);
  for (int i = 0; i < shape.output * batch; ++i) {
    EXPECT_NEAR(ws.output().data()[i], y_ref[i], 1e-5 * (1.0 + std::abs(y_ref[i])));
  }

  Floats grad_params(mlp.num_params(), 0.0f);
  Floats grad_x(x.size(), NAN);
  mlp.backward(params.data(), x.data(), r.data(), ws, grad_params.data(), grad_x.data());

  auto loss_ref = [&](const Doubles& p, const Doubles& in) {
    return dot(r_d, reference_forward(shape, p, in, batch));
  };
  // The float network's loss, summed in double; a perturbation flips no activation when
  // the pre-activation signs of the reference at the perturbed point are unchanged.
  auto loss_float = [&](const Floats& p, const Floats& in) {
    MlpWorkspace w(shape, batch);
    mlp.forward(p.data(), in.data(), batch, w);
    double l = 0.0;
    for (int i = 0; i < shape.output * batch; ++i) l += r_d[i] * w.output().data()[i];
    return l;
  };
  auto same_signs = [&](const Doubles& p, const Doubles& in) {
    Doubles q;
    reference_forward(shape, p, in, batch, &q);
    for (size_t i = 0; i < q.size(); ++i) {
      if ((q[i] > 0.0) != (pre[i] > 0.0)) return false;
    }
    return true;
  };

  const double h = 1e-6, h_float = 1e-2;
  int float_checked = 0, float_skipped = 0;
  auto check_one = [&](double analytic, Doubles& pd, Doubles& xd, double& coord_d, Floats& pf,
                       Floats& xf, float& coord_f, const char* what, int index) {
    const double saved_d = coord_d;
    coord_d = saved_d + h;
    const double up = loss_ref(pd, xd);
    coord_d = saved_d - h;
    const double down = loss_ref(pd, xd);
    coord_d = saved_d;
    const double numeric = (up - down) / (2.0 * h);
    EXPECT_NEAR(analytic, numeric, 2e-5 + 1e-4 * std::abs(numeric)) << what << " " << index;

    const float saved_f = coord_f;
    coord_d = saved_d + h_float;
    const bool up_ok = same_signs(pd, xd);
    coord_d = saved_d - h_float;
    const bool down_ok = same_signs(pd, xd);
    coord_d = saved_d;
    if (!up_ok || !down_ok) {
      ++float_skipped;
      return;
    }
    coord_f = saved_f + static_cast<float>(h_float);
    const double up_f = loss_float(pf, xf);
    coord_f = saved_f - static_cast<float>(h_float);
    const double down_f = loss_float(pf, xf);
    coord_f = saved_f;
    const double numeric_f = (up_f - down_f) / (2.0 * h_float);
    ++float_checked;
    EXPECT_NEAR(analytic, numeric_f, 2e-4 + 1e-3 * std::abs(numeric_f)) << what << " " << index;
  };

  Doubles pd = params_d, xd = x_d;
  Floats pf = params, xf = x;
  for (int i = 0; i < mlp.num_params(); ++i) {
    check_one(grad_params[i], pd, xd, pd[i], pf, xf, pf[i], "param", i);
  }
  for (size_t i = 0; i < x.size(); ++i) {
    check_one(grad_x[i], pd, xd, xd[i], pf, xf, xf[i], "input", static_cast<int>(i));
  }
  // Most coordinates are also checked on the float network itself.
  EXPECT_GT(float_checked, 4 * float_skipped);
}

class MlpGradientTest : public testing::TestWithParam<std::tuple<Activation, Activation>> {};

TEST_P(MlpGradientTest, ThreeLayersMatchFiniteDifferences) {
  const auto [hidden_act, output_act] = GetParam();
  check_gradients(make_shape(5, {7, 6}, 4, hidden_act, output_act), 3, 12);
  check_gradients(make_shape(3, {9}, 2, hidden_act, output_act), 4, 13);
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpGradientTest,
                         testing::Combine(testing::Values(Activation::kIdentity, Activation::kRelu,
                                                          Activation::kLeakyRelu),
                                          testing::Values(Activation::kIdentity, Activation::kRelu,
                                                          Activation::kLeakyRelu)));

TEST(MlpGradientTest, SingleLayerOfEachActivationMatchesFiniteDifferences) {
  for (const Activation act : {Activation::kIdentity, Activation::kRelu, Activation::kLeakyRelu}) {
    check_gradients(make_shape(6, {}, 4, Activation::kRelu, act), 5, 11);
  }
}

TEST(MlpGradientTest, ActorAndCriticShapesMatchFiniteDifferences) {
  check_gradients(make_shape(18, {64, 64}, 5, Activation::kRelu, Activation::kIdentity), 3, 21);
  check_gradients(make_shape(69, {64, 64}, 1, Activation::kRelu, Activation::kIdentity), 2, 22);
}

TEST(MlpBackwardTest, AddsToGradParamsAndOptionalOutputsAreIndependent) {
  const Mlp mlp(make_shape(4, {8, 8}, 3, Activation::kRelu, Activation::kIdentity));
  Rng rng(5);
  Floats params(mlp.num_params());
  mlp.init(params.data(), rng);
  const int batch = 6;
  const Floats x = normal_floats(4 * batch, rng), g = normal_floats(3 * batch, rng);
  MlpWorkspace ws(mlp.shape(), batch);
  mlp.forward(params.data(), x.data(), batch, ws);

  Floats once(mlp.num_params(), 0.0f), twice(mlp.num_params(), 0.0f);
  Floats gx_full(x.size()), gx_only(x.size());
  mlp.backward(params.data(), x.data(), g.data(), ws, once.data(), gx_full.data());
  mlp.backward(params.data(), x.data(), g.data(), ws, twice.data(), nullptr);
  mlp.backward(params.data(), x.data(), g.data(), ws, twice.data(), nullptr);
  mlp.backward(params.data(), x.data(), g.data(), ws, nullptr, gx_only.data());
  for (int i = 0; i < mlp.num_params(); ++i) EXPECT_FLOAT_EQ(twice[i], 2.0f * once[i]);
  EXPECT_EQ(gx_full, gx_only);  // the same operations with or without parameter gradients
}

// Columns are samples: results for a column do not depend on the batch around it, on the
// batch size, or on what a larger earlier batch left in the workspace.
TEST(MlpBatchTest, ColumnsAreIndependentOfBatchComposition) {
  const MlpShape shape = make_shape(10, {16, 16}, 3, Activation::kRelu, Activation::kIdentity);
  const Mlp mlp(shape);
  Rng rng(8);
  Floats params(mlp.num_params());
  mlp.init(params.data(), rng);
  const int max_batch = 40;
  const Floats x = normal_floats(10 * max_batch, rng), g = normal_floats(3 * max_batch, rng);
  MlpWorkspace ws(shape, max_batch);

  mlp.forward(params.data(), x.data(), max_batch, ws);
  const Floats y_full(ws.output().data(), ws.output().data() + 3 * max_batch);
  Floats gp_full(mlp.num_params(), 0.0f), gx_full(x.size());
  mlp.backward(params.data(), x.data(), g.data(), ws, gp_full.data(), gx_full.data());

  // A permuted sub-batch of 13 columns, in a workspace that held the full batch before.
  std::vector<int> cols(max_batch);
  std::iota(cols.begin(), cols.end(), 0);
  for (int i = max_batch - 1; i > 0; --i) std::swap(cols[i], cols[rng.below(i + 1)]);
  cols.resize(13);
  const int batch = static_cast<int>(cols.size());
  Floats xs(10 * batch), gs(3 * batch);
  for (int j = 0; j < batch; ++j) {
    std::copy_n(x.begin() + 10 * cols[j], 10, xs.begin() + 10 * j);
    std::copy_n(g.begin() + 3 * cols[j], 3, gs.begin() + 3 * j);
  }
  mlp.forward(params.data(), xs.data(), batch, ws);
  EXPECT_EQ(ws.output().cols(), batch);
  Floats gp_sub(mlp.num_params(), 0.0f), gx_sub(xs.size());
  for (int j = 0; j < batch; ++j) {
    for (int i = 0; i < 3; ++i) {
      const float full = y_full[3 * cols[j] + i];
      EXPECT_NEAR(ws.output()(i, j), full, 1e-6f * (1.0f + std::abs(full)));
    }
  }
  mlp.backward(params.data(), xs.data(), gs.data(), ws, gp_sub.data(), gx_sub.data());
  for (int j = 0; j < batch; ++j) {
    for (int k = 0; k < 10; ++k) {
      const float full = gx_full[10 * cols[j] + k];
      EXPECT_NEAR(gx_sub[10 * j + k], full, 1e-6f * (1.0f + std::abs(full)));
    }
  }

  // The parameter gradient of a batch is the sum of the per-sample gradients.
  Floats gp_sum(mlp.num_params(), 0.0f);
  MlpWorkspace ws1(shape, 1);
  for (int j = 0; j < batch; ++j) {
    mlp.forward(params.data(), xs.data() + 10 * j, 1, ws1);
    mlp.backward(params.data(), xs.data() + 10 * j, gs.data() + 3 * j, ws1, gp_sum.data(), nullptr);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(ws1.output()(i, 0), y_full[3 * cols[j] + i], 1e-5f);
    }
  }
  for (int i = 0; i < mlp.num_params(); ++i) {
    EXPECT_NEAR(gp_sub[i], gp_sum[i], 1e-5f * (1.0f + std::abs(gp_sum[i])));
  }
}

// The MADDPG actor gradient: L = -mean_b Q(obs, a_other, softmax(actor(obs)/T)) w.r.t. the
// actor parameters, with the actor's action a slice in the middle of the critic input.
TEST(MlpComposedTest, ActorGradientThroughSoftmaxAndCriticInputSlice) {
  const int obs_dim = 6, act_dim = 4, other_dim = 3, batch = 5;
  const int critic_in = obs_dim + act_dim + other_dim;
  const int act_row = obs_dim;  // rows [obs | a_self | a_other] of the critic input
  const float temperature = 0.7f;
  const Mlp actor(make_shape(obs_dim, {8, 8}, act_dim, Activation::kRelu, Activation::kIdentity));
  const Mlp critic(make_shape(critic_in, {9, 7}, 1, Activation::kRelu, Activation::kIdentity));
  Rng rng(31);
  Floats actor_params(actor.num_params()), critic_params(critic.num_params());
  actor.init(actor_params.data(), rng);
  critic.init(critic_params.data(), rng);
  const Floats obs = normal_floats(obs_dim * batch, rng);
  // An Eigen matrix rather than a vector of 15 floats: GCC 12 warns (-Warray-bounds) about
  // the 16-float packet path of a copy from so small a heap block, a path never taken.
  Matrix other(other_dim, batch);
  for (int i = 0; i < other.size(); ++i) other.data()[i] = rng.uniform_float();

  // Analytic: forward actor, softmax, assemble the critic input, backward down the chain.
  MlpWorkspace actor_ws(actor.shape(), batch), critic_ws(critic.shape(), batch);
  actor.forward(actor_params.data(), obs.data(), batch, actor_ws);
  Floats scaled(actor_ws.output().data(), actor_ws.output().data() + act_dim * batch);
  for (auto& v : scaled) v /= temperature;
  Floats action(act_dim * batch);
  softmax(scaled.data(), act_dim, batch, action.data());
  Matrix critic_x(critic_in, batch);
  critic_x.topRows(obs_dim) = ConstMatMap(obs.data(), obs_dim, batch);
  critic_x.middleRows(act_row, act_dim) = ConstMatMap(action.data(), act_dim, batch);
  critic_x.bottomRows(other_dim) = other;
  critic.forward(critic_params.data(), critic_x.data(), batch, critic_ws);
  const Floats grad_q(batch, -1.0f / batch);
  Matrix grad_critic_x(critic_in, batch);
  critic.backward(critic_params.data(), critic_x.data(), grad_q.data(), critic_ws, nullptr,
                  grad_critic_x.data());
  const Matrix grad_action = grad_critic_x.middleRows(act_row, act_dim);  // contiguous copy
  Floats grad_logits(act_dim * batch);
  softmax_backward(action.data(), grad_action.data(), act_dim, batch, temperature,
                   grad_logits.data());
  Floats grad_actor(actor.num_params(), 0.0f);
  actor.backward(actor_params.data(), obs.data(), grad_logits.data(), actor_ws, grad_actor.data(),
                 nullptr);

  // Reference: the same loss in double.
  const Doubles obs_d = to_doubles(obs);
  const Doubles other_d(other.data(), other.data() + other.size());
  const Doubles critic_d = to_doubles(critic_params);
  Doubles critic_pre;
  auto loss = [&](const Doubles& actor_p, Doubles* pre) {
    const Doubles logits = reference_forward(actor.shape(), actor_p, obs_d, batch, pre);
    Doubles in(static_cast<size_t>(critic_in) * batch);
    for (int j = 0; j < batch; ++j) {
      double max = -INFINITY, sum = 0.0;
      for (int i = 0; i < act_dim; ++i) max = std::max(max, logits[j * act_dim + i]);
      for (int i = 0; i < act_dim; ++i) {
        sum += std::exp((logits[j * act_dim + i] - max) / temperature);
      }
      for (int k = 0; k < obs_dim; ++k) in[j * critic_in + k] = obs_d[j * obs_dim + k];
      for (int i = 0; i < act_dim; ++i) {
        in[j * critic_in + act_row + i] =
            std::exp((logits[j * act_dim + i] - max) / temperature) / sum;
      }
      for (int k = 0; k < other_dim; ++k) {
        in[j * critic_in + act_row + act_dim + k] = other_d[j * other_dim + k];
      }
    }
    const Doubles q = reference_forward(critic.shape(), critic_d, in, batch, pre);
    return -std::accumulate(q.begin(), q.end(), 0.0) / batch;
  };
  Doubles pre;
  Doubles p = to_doubles(actor_params);
  const double l0 = loss(p, &pre);
  ASSERT_GT(min_abs(pre), 1e-4);  // away from ReLU kinks
  EXPECT_NEAR(critic_ws.output().sum() / -batch, l0, 1e-5);
  const double h = 1e-6;
  double max_abs_grad = 0.0;
  for (int i = 0; i < actor.num_params(); ++i) {
    const double saved = p[i];
    p[i] = saved + h;
    const double up = loss(p, nullptr);
    p[i] = saved - h;
    const double down = loss(p, nullptr);
    p[i] = saved;
    const double numeric = (up - down) / (2.0 * h);
    max_abs_grad = std::max(max_abs_grad, std::abs(numeric));
    EXPECT_NEAR(grad_actor[i], numeric, 1e-5 + 1e-4 * std::abs(numeric)) << "param " << i;
  }
  EXPECT_GT(max_abs_grad, 1e-3);  // the check is not vacuous
}

// Orthogonal init: tall layers have orthonormal columns, wide ones orthonormal rows, each
// times its gain; biases zero; the same seed gives the same block.
TEST(MlpInit, OrthogonalLayersTallAndWide) {
  MlpShape shape;
  shape.input = 10;
  shape.hidden = {32, 4};  // 10 -> 32 tall, 32 -> 4 wide, 4 -> 6 tall
  shape.output = 6;
  const Mlp mlp(shape);
  std::vector<float> a(mlp.num_params(), 1.0f), b(mlp.num_params(), 1.0f);
  Rng r1(3), r2(3);
  mlp.init_orthogonal(a.data(), r1, std::sqrt(2.0f), 1.0f);
  mlp.init_orthogonal(b.data(), r2, std::sqrt(2.0f), 1.0f);
  EXPECT_EQ(a, b);
  for (int l = 0; l < shape.num_layers(); ++l) {
    const int rows = shape.layer_out(l), cols = shape.layer_in(l);
    const ConstMatMap w(a.data() + shape.weight_offset(l), rows, cols);
    const Matrix gram = rows >= cols ? Matrix(w.transpose() * w) : Matrix(w * w.transpose());
    const double gain2 = l == shape.num_layers() - 1 ? 1.0 : 2.0;
    EXPECT_LT((gram - gain2 * Matrix::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff(),
              1e-5)
        << "layer " << l;
    for (int i = 0; i < rows; ++i) EXPECT_EQ(a[shape.bias_offset(l) + i], 0.0f);
  }
}

}  // namespace
}  // namespace cimarl::nn
