// Multi-layer perceptrons on Eigen, float32, with hand-written backward passes.
//
// A network is its shape (immutable, `MlpShape`) plus a parameter block (one contiguous
// float array owned by the caller); layers are views into that block. Copying, averaging,
// checksumming and broadcasting a network are therefore one memcpy over the block.
//
// Batches are column-major matrices of `features x batch`: each column is one sample.
// Layer l computes  y = act(W_l x + b_l)  with W_l stored column-major (out x in) at
// weight_offset(l) and b_l (out) right after it at bias_offset(l).
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/StdVector>

#include "common/random.h"

namespace cimarl::nn {

using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
using MatMap = Eigen::Map<Matrix>;
using ConstMatMap = Eigen::Map<const Matrix>;
using Vector = Eigen::Matrix<float, Eigen::Dynamic, 1>;
// Parameter, gradient and optimiser-state blocks. Aligned to Eigen's packet size so that
// vectorised loops never start with a scalar prologue whose length depends on where the
// block happens to sit: results are then bit-identical for any two copies of a network.
using Params = std::vector<float, Eigen::aligned_allocator<float>>;

enum class Activation { kIdentity, kRelu, kLeakyRelu };

struct MlpShape {
  int input = 0;
  std::vector<int> hidden;  // widths of the hidden layers
  int output = 0;
  Activation hidden_activation = Activation::kRelu;
  Activation output_activation = Activation::kIdentity;
  float leaky_slope = 0.01f;

  int num_layers() const { return static_cast<int>(hidden.size()) + 1; }
  int layer_in(int l) const { return l == 0 ? input : hidden[l - 1]; }
  int layer_out(int l) const { return l == num_layers() - 1 ? output : hidden[l]; }
  int weight_offset(int l) const;  // first float of W_l in the block
  int bias_offset(int l) const;    // first float of b_l in the block
  int num_params() const;
  // Throws std::invalid_argument when a size is not positive.
  void validate() const;
};

// Activations of the last forward pass, kept for the backward pass. Sized once for
// `max_batch` samples; forward/backward never allocate.
class MlpWorkspace {
 public:
  MlpWorkspace() = default;
  MlpWorkspace(const MlpShape& shape, int max_batch);

  int max_batch() const { return max_batch_; }
  int batch() const { return batch_; }
  // Output of the last forward pass: output x batch.
  ConstMatMap output() const;

 private:
  friend class Mlp;
  int max_batch_ = 0;
  int batch_ = 0;
  std::vector<Matrix> post_;   // per layer: activation output (layer_out x max_batch)
  std::vector<Matrix> delta_;  // per layer: gradient scratch (layer_out x max_batch)
};

class Mlp {
 public:
  Mlp() = default;
  explicit Mlp(MlpShape shape);

  const MlpShape& shape() const { return shape_; }
  int num_params() const { return shape_.num_params(); }

  // PyTorch's nn.Linear default: W and b uniform in +-1/sqrt(fan_in).
  void init(float* params, Rng& rng) const;

  // The RND reference's init: each W_l a (semi-)orthogonal matrix (torch.nn.init.orthogonal_:
  // QR of a standard normal matrix, signs fixed by diag(R)) times `hidden_gain`, the last
  // layer's times `output_gain`; biases zero.
  void init_orthogonal(float* params, Rng& rng, float hidden_gain, float output_gain) const;

  // x: input x batch (column-major, leading dimension `input`). Keeps activations in ws;
  // the result is ws.output(). batch <= ws.max_batch().
  void forward(const float* params, const float* x, int batch, MlpWorkspace& ws) const;

  // Backward pass of the last forward(params, x, batch, ws).
  // grad_out: output x batch, dL/d(output).
  // grad_params: if not null, dL/d(params) is ADDED to it (num_params floats).
  // grad_x: if not null, dL/dx is WRITTEN to it (input x batch).
  void backward(const float* params, const float* x, const float* grad_out, MlpWorkspace& ws,
                float* grad_params, float* grad_x) const;

 private:
  MlpShape shape_;
};

}  // namespace cimarl::nn
