#include "nn/functions.h"

#include <algorithm>
#include <cmath>

namespace cimarl::nn {
namespace {

using ConstArrayMap = Eigen::Map<const Eigen::ArrayXXf>;
using ArrayMap = Eigen::Map<Eigen::ArrayXXf>;

// Applies the elementwise Eigen function f to x[0, n) through a 64-byte aligned buffer
// padded with `pad` to whole packets, so that every value goes through the same vectorised
// code whatever x's address and n. (On an unaligned map Eigen computes the head up to the
// first aligned address and the tail with scalar libm calls, whose results differ from the
// vectorised ones in the last bit: outputs would depend on where a buffer sits, or on how a
// batch is split across threads.)
template <typename F>
void apply_packetwise(float* x, size_t n, float pad, F f) {
  constexpr size_t kChunk = 256, kPacket = 16;
  alignas(64) float buf[kChunk];
  for (size_t c = 0; c < n; c += kChunk) {
    const size_t m = std::min(kChunk, n - c);
    const size_t padded = (m + kPacket - 1) / kPacket * kPacket;
    std::copy_n(x + c, m, buf);
    std::fill(buf + m, buf + padded, pad);
    Eigen::Map<Eigen::ArrayXf, Eigen::Aligned64> block(buf, static_cast<Eigen::Index>(padded));
    f(block);
    std::copy_n(buf, m, x + c);
  }
}

// In place: every column of the dim x batch block y becomes its softmax. The maxima are
// taken off column by column (so exp never overflows), exp runs vectorised over the whole
// block, and each column is summed in index order.
void softmax_in_place(float* y, int dim, int batch) {
  for (int j = 0; j < batch; ++j) {
    float* col = y + static_cast<size_t>(j) * dim;
    const float max = *std::max_element(col, col + dim);
    for (int k = 0; k < dim; ++k) col[k] -= max;
  }
  apply_packetwise(y, static_cast<size_t>(dim) * batch, 0.0f, [](auto& v) { v = v.exp(); });
  for (int j = 0; j < batch; ++j) {
    float* col = y + static_cast<size_t>(j) * dim;
    float sum = 0.0f;
    for (int k = 0; k < dim; ++k) sum += col[k];
    const float inv = 1.0f / sum;
    for (int k = 0; k < dim; ++k) col[k] *= inv;
  }
}

}  // namespace

void softmax(const float* x, int dim, int batch, float* y) {
  if (x != y) std::copy_n(x, static_cast<size_t>(dim) * batch, y);
  softmax_in_place(y, dim, batch);
}

void fill_uniform_open(Rng& rng, int n, float* u) {
  for (int i = 0; i < n; ++i) u[i] = rng.uniform_open_float();
}

void uniform_to_gumbel(float* u, int n) {
  apply_packetwise(u, static_cast<size_t>(n), 0.5f, [](auto& v) { v = -(-v.log()).log(); });
}

void perturbed_softmax(const float* logits, const float* g, int dim, int batch, float temperature,
                       float* y) {
  const size_t n = static_cast<size_t>(dim) * batch;
  const float inv_temperature = 1.0f / temperature;
  for (size_t i = 0; i < n; ++i) y[i] = (logits[i] + g[i]) * inv_temperature;
  softmax_in_place(y, dim, batch);
}

void one_hot_argmax(const float* z, const float* g, int dim, int batch, float* y) {
  for (int j = 0; j < batch; ++j) {
    const size_t col = static_cast<size_t>(j) * dim;
    int best = 0;
    float best_value = -INFINITY;
    for (int k = 0; k < dim; ++k) {
      const float v = z[col + k] + (g != nullptr ? g[col + k] : 0.0f);
      if (v > best_value) {
        best_value = v;
        best = k;
      }
    }
    for (int k = 0; k < dim; ++k) y[col + k] = k == best ? 1.0f : 0.0f;
  }
}

void gumbel_softmax(const float* logits, int dim, int batch, float temperature, Rng& rng,
                    float* y) {
  const int n = dim * batch;
  fill_uniform_open(rng, n, y);
  uniform_to_gumbel(y, n);
  perturbed_softmax(logits, y, dim, batch, temperature, y);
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

float masked_mse_loss(const float* pred, const float* target, const float* mask, int n_active,
                      int n, float* grad) {
  if (mask == nullptr || n_active == n) return mse_loss(pred, target, n, grad);
  if (n_active <= 0) {
    if (grad != nullptr) std::fill_n(grad, n, 0.0f);
    return 0.0f;
  }
  double sum = 0;
  for (int b = 0; b < n; ++b) {
    if (mask[b] != 0.0f) sum += static_cast<double>(pred[b] - target[b]) * (pred[b] - target[b]);
  }
  const float loss = static_cast<float>(sum / n_active);
  if (grad != nullptr) {
    const float scale = 2.0f / static_cast<float>(n_active);
    for (int b = 0; b < n; ++b) grad[b] = mask[b] != 0.0f ? scale * (pred[b] - target[b]) : 0.0f;
  }
  return loss;
}

void mask_columns(float* grad, int rows, int batch, const float* mask, int n_active) {
  if (mask == nullptr || n_active == batch) return;
  const float scale = n_active > 0 ? static_cast<float>(batch) / static_cast<float>(n_active) : 0;
  ArrayMap g(grad, rows, batch);
  for (int b = 0; b < batch; ++b) g.col(b) *= mask[b] != 0.0f ? scale : 0.0f;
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
