#include "nn/mlp.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/QR>

namespace cimarl::nn {
namespace {

using VecMap = Eigen::Map<Vector>;
using ConstVecMap = Eigen::Map<const Vector>;

// y = act(y + b) in one pass over y.
void add_bias_and_activate(MatMap y, const ConstVecMap& b, Activation act, float slope) {
  switch (act) {
    case Activation::kIdentity:
      y.colwise() += b;
      break;
    case Activation::kRelu:
      y = (y.colwise() + b).cwiseMax(0.0f);
      break;
    case Activation::kLeakyRelu:
      y = (y.colwise() + b).unaryExpr([slope](float v) { return v > 0.0f ? v : slope * v; });
      break;
  }
}

// delta *= act'(pre), with the derivative read off the activation output: for ReLU and
// leaky ReLU (positive slope) post > 0 exactly when pre > 0; at 0 the derivative is taken
// from the left, as PyTorch does.
void multiply_by_derivative(MatMap delta, ConstMatMap post, Activation act, float slope) {
  switch (act) {
    case Activation::kIdentity:
      break;
    case Activation::kRelu:
      delta = (post.array() > 0.0f).select(delta, 0.0f);
      break;
    case Activation::kLeakyRelu:
      delta = (post.array() > 0.0f).select(delta, slope * delta);
      break;
  }
}

// Eigen's GEMM packs its operands into buffers taken from the stack up to
// EIGEN_STACK_ALLOCATION_LIMIT (128 KiB) and from the heap above that. Products are split
// along the batch into chunks whose packed operands stay near 64 KiB, so none allocates.
constexpr int kPackedFloats = 16384;

int batch_chunk(int depth) { return std::max(16, kPackedFloats / std::max(depth, 1) / 16 * 16); }

// out = lhs * rhs, chunk of columns after chunk of columns (lhs is W or W^T).
template <typename Lhs>
void multiply_by_column_chunks(MatMap out, const Lhs& lhs, ConstMatMap rhs) {
  const int cols = static_cast<int>(rhs.cols());
  const int chunk = batch_chunk(static_cast<int>(rhs.rows()));
  for (int c = 0; c < cols; c += chunk) {
    const int n = std::min(chunk, cols - c);
    out.middleCols(c, n).noalias() = lhs * rhs.middleCols(c, n);
  }
}

// grad_w += delta * x^T, summed over the batch chunk by chunk.
void accumulate_outer_by_chunks(MatMap grad_w, ConstMatMap delta, ConstMatMap x) {
  const int cols = static_cast<int>(delta.cols());
  const int chunk = batch_chunk(static_cast<int>(std::max(delta.rows(), x.rows())));
  for (int c = 0; c < cols; c += chunk) {
    const int n = std::min(chunk, cols - c);
    grad_w.noalias() += delta.middleCols(c, n) * x.middleCols(c, n).transpose();
  }
}

}  // namespace

int MlpShape::weight_offset(int l) const {
  int offset = 0;
  for (int k = 0; k < l; ++k) offset += layer_out(k) * (layer_in(k) + 1);
  return offset;
}

int MlpShape::bias_offset(int l) const { return weight_offset(l) + layer_out(l) * layer_in(l); }

int MlpShape::num_params() const { return weight_offset(num_layers()); }

void MlpShape::validate() const {
  if (input <= 0) {
    throw std::invalid_argument("MlpShape.input must be positive, got " + std::to_string(input));
  }
  for (size_t i = 0; i < hidden.size(); ++i) {
    if (hidden[i] <= 0) {
      throw std::invalid_argument("MlpShape.hidden[" + std::to_string(i) +
                                  "] must be positive, got " + std::to_string(hidden[i]));
    }
  }
  if (output <= 0) {
    throw std::invalid_argument("MlpShape.output must be positive, got " + std::to_string(output));
  }
  if (!std::isfinite(leaky_slope)) {
    throw std::invalid_argument("MlpShape.leaky_slope must be finite");
  }
}

MlpWorkspace::MlpWorkspace(const MlpShape& shape, int max_batch) : max_batch_(max_batch) {
  shape.validate();
  if (max_batch <= 0) {
    throw std::invalid_argument("MlpWorkspace max_batch must be positive, got " +
                                std::to_string(max_batch));
  }
  post_.reserve(shape.num_layers());
  delta_.reserve(shape.num_layers());
  for (int l = 0; l < shape.num_layers(); ++l) {
    post_.emplace_back(shape.layer_out(l), max_batch);
    delta_.emplace_back(shape.layer_out(l), max_batch);
  }
}

ConstMatMap MlpWorkspace::output() const {
  const Matrix& last = post_.back();
  return ConstMatMap(last.data(), last.rows(), batch_);
}

Mlp::Mlp(MlpShape shape) : shape_(std::move(shape)) { shape_.validate(); }

void Mlp::init(float* params, Rng& rng) const {
  for (int l = 0; l < shape_.num_layers(); ++l) {
    const float bound = 1.0f / std::sqrt(static_cast<float>(shape_.layer_in(l)));
    const int count = shape_.layer_out(l) * (shape_.layer_in(l) + 1);  // W_l then b_l
    float* p = params + shape_.weight_offset(l);
    for (int i = 0; i < count; ++i) p[i] = static_cast<float>(rng.uniform(-bound, bound));
  }
}

void Mlp::init_orthogonal(float* params, Rng& rng, float hidden_gain, float output_gain) const {
  using DMatrix = Eigen::MatrixXd;
  for (int l = 0; l < shape_.num_layers(); ++l) {
    const int rows = shape_.layer_out(l), cols = shape_.layer_in(l);
    // QR of the taller orientation gives orthonormal columns; transpose back if wide.
    const bool wide = cols > rows;
    const int tall = wide ? cols : rows, narrow = wide ? rows : cols;
    DMatrix g(tall, narrow);
    for (int j = 0; j < narrow; ++j) {
      for (int i = 0; i < tall; ++i) g(i, j) = rng.normal();
    }
    Eigen::HouseholderQR<DMatrix> qr(g);
    DMatrix q = qr.householderQ() * DMatrix::Identity(tall, narrow);
    const DMatrix& r = qr.matrixQR();
    for (int j = 0; j < narrow; ++j) {
      if (r(j, j) < 0) q.col(j) = -q.col(j);
    }
    const double gain = l == shape_.num_layers() - 1 ? output_gain : hidden_gain;
    MatMap w(params + shape_.weight_offset(l), rows, cols);
    if (wide) {
      w = (gain * q.transpose()).cast<float>();
    } else {
      w = (gain * q).cast<float>();
    }
    std::fill_n(params + shape_.bias_offset(l), rows, 0.0f);
  }
}

void Mlp::forward(const float* params, const float* x, int batch, MlpWorkspace& ws) const {
  ws.batch_ = batch;
  const float* in = x;
  for (int l = 0; l < shape_.num_layers(); ++l) {
    const int n_in = shape_.layer_in(l);
    const int n_out = shape_.layer_out(l);
    const ConstMatMap w(params + shape_.weight_offset(l), n_out, n_in);
    const ConstVecMap b(params + shape_.bias_offset(l), n_out);
    // The first `batch` columns of a column-major out x max_batch matrix are contiguous.
    MatMap y(ws.post_[l].data(), n_out, batch);
    multiply_by_column_chunks(y, w, ConstMatMap(in, n_in, batch));
    const bool last = l == shape_.num_layers() - 1;
    add_bias_and_activate(y, b, last ? shape_.output_activation : shape_.hidden_activation,
                          shape_.leaky_slope);
    in = y.data();
  }
}

void Mlp::backward(const float* params, const float* x, const float* grad_out, MlpWorkspace& ws,
                   float* grad_params, float* grad_x) const {
  const int batch = ws.batch_;
  const int last = shape_.num_layers() - 1;
  // delta: dL/d(pre-activation) of layer l, out_l x batch.
  const float* delta = grad_out;
  if (shape_.output_activation != Activation::kIdentity) {
    MatMap d(ws.delta_[last].data(), shape_.output, batch);
    d = ConstMatMap(grad_out, shape_.output, batch);
    multiply_by_derivative(d, ConstMatMap(ws.post_[last].data(), shape_.output, batch),
                           shape_.output_activation, shape_.leaky_slope);
    delta = d.data();
  }
  for (int l = last; l >= 0; --l) {
    const int n_in = shape_.layer_in(l);
    const int n_out = shape_.layer_out(l);
    const ConstMatMap d(delta, n_out, batch);
    const ConstMatMap in(l == 0 ? x : ws.post_[l - 1].data(), n_in, batch);
    if (grad_params != nullptr) {
      MatMap gw(grad_params + shape_.weight_offset(l), n_out, n_in);
      VecMap gb(grad_params + shape_.bias_offset(l), n_out);
      accumulate_outer_by_chunks(gw, d, in);
      gb.noalias() += d.rowwise().sum();
    }
    const ConstMatMap w(params + shape_.weight_offset(l), n_out, n_in);
    if (l > 0) {
      MatMap d_prev(ws.delta_[l - 1].data(), n_in, batch);
      multiply_by_column_chunks(d_prev, w.transpose(), d);
      multiply_by_derivative(d_prev, in, shape_.hidden_activation, shape_.leaky_slope);
      delta = d_prev.data();
    } else if (grad_x != nullptr) {
      multiply_by_column_chunks(MatMap(grad_x, n_in, batch), w.transpose(), d);
    }
  }
}

}  // namespace cimarl::nn
