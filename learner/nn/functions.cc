#include "learner/nn/functions.h"

#include <cmath>

namespace cimarl::nn {
namespace {

using ConstArrayMap = Eigen::Map<const Eigen::ArrayXXf>;
using ArrayMap = Eigen::Map<Eigen::ArrayXXf>;

// y = softmax(x) for one column; x and y may be the same memory.
void softmax_column(const float* x, int dim, float* y) {
  const Eigen::Map<const Eigen::ArrayXf> in(x, dim);
  Eigen::Map<Eigen::ArrayXf> out(y, dim);
  const float max = in.maxCoeff();  // subtracted so that exp never overflows
  out = (in - max).exp();
  out *= 1.0f / out.sum();
}

}  // namespace

void softmax(const float* x, int dim, int batch, float* y) {
  for (int j = 0; j < batch; ++j) softmax_column(x + j * dim, dim, y + j * dim);
}

void gumbel_softmax(const float* logits, int dim, int batch, float temperature, Rng& rng,
                    float* y) {
  const float inv_temperature = 1.0f / temperature;
  for (int j = 0; j < batch; ++j) {
    const float* z = logits + j * dim;
    float* out = y + j * dim;
    for (int i = 0; i < dim; ++i) {
      out[i] = (z[i] + static_cast<float>(rng.gumbel())) * inv_temperature;
    }
    softmax_column(out, dim, out);
  }
}

void softmax_backward(const float* y, const float* grad_y, int dim, int batch, float temperature,
                      float* grad_z) {
  const ConstArrayMap s(y, dim, batch);
  const ConstArrayMap g(grad_y, dim, batch);
  ArrayMap out(grad_z, dim, batch);
  const float inv_temperature = 1.0f / temperature;
  // dL/dz = y * (g - <y, g>) / T, column by column.
  for (int j = 0; j < batch; ++j) {
    const float dot = (s.col(j) * g.col(j)).sum();
    out.col(j) = inv_temperature * s.col(j) * (g.col(j) - dot);
  }
}

float mse_loss(const float* pred, const float* target, int n, float* grad) {
  const Eigen::Map<const Eigen::ArrayXf> p(pred, n);
  const Eigen::Map<const Eigen::ArrayXf> t(target, n);
  // Summed in double: batches of 1024 squared errors of very different sizes.
  const float loss = static_cast<float>((p - t).cast<double>().square().sum() / n);
  // Written after the loss so that grad may alias pred.
  if (grad != nullptr) {
    Eigen::Map<Eigen::ArrayXf>(grad, n) = (2.0f / static_cast<float>(n)) * (p - t);
  }
  return loss;
}

void column_l2_distance(const float* a, const float* c, int dim, int batch, float* e) {
  const ConstArrayMap am(a, dim, batch);
  const ConstArrayMap cm(c, dim, batch);
  for (int j = 0; j < batch; ++j) e[j] = std::sqrt((am.col(j) - cm.col(j)).square().sum());
}

void column_l2_distance_mean_backward(const float* a, const float* c, const float* e, int dim,
                                      int batch, float* grad_a) {
  const ConstArrayMap am(a, dim, batch);
  const ConstArrayMap cm(c, dim, batch);
  ArrayMap out(grad_a, dim, batch);
  const float inv_batch = 1.0f / static_cast<float>(batch);
  for (int j = 0; j < batch; ++j) {
    if (e[j] > 0.0f) {
      out.col(j) = (inv_batch / e[j]) * (am.col(j) - cm.col(j));
    } else {
      out.col(j).setZero();
    }
  }
}

}  // namespace cimarl::nn
