// Batched functions with their backward passes, on column-major `dim x batch` matrices.
#pragma once

#include "common/random.h"
#include "nn/mlp.h"

namespace cimarl::nn {

// y = softmax(x) per column.
void softmax(const float* x, int dim, int batch, float* y);

// n uniform floats in (0, 1) from rng (Rng::uniform_open_float), in order.
void fill_uniform_open(Rng& rng, int n, float* u);

// In place, u in (0, 1) becomes standard Gumbel noise -log(-log(u)) (vectorised).
void uniform_to_gumbel(float* u, int n);

// y = softmax((logits + g) / temperature) per column; g may be the same memory as y.
void perturbed_softmax(const float* logits, const float* g, int dim, int batch, float temperature,
                       float* y);

// One-hot of the argmax of each column of z + g (g null: of z). With g standard Gumbel
// noise this is a categorical sample of softmax(z) (the Gumbel-max trick). Ties go to the
// first index.
void one_hot_argmax(const float* z, const float* g, int dim, int batch, float* y);

// Soft Gumbel-softmax sample per column: y = softmax((logits + g) / temperature) with
// g standard Gumbel noise drawn from rng, column after column (dim draws per column).
void gumbel_softmax(const float* logits, int dim, int batch, float temperature, Rng& rng, float* y);

// Backward of y = softmax(z / temperature) given y and dL/dy: writes dL/dz.
// Serves softmax (temperature 1) and the Gumbel-softmax sample (noise is constant).
void softmax_backward(const float* y, const float* grad_y, int dim, int batch, float temperature,
                      float* grad_z);

// Mean squared error  L = mean_b (pred_b - target_b)^2  over `n` values;
// writes dL/dpred into grad (if not null) and returns L.
float mse_loss(const float* pred, const float* target, int n, float* grad);

// The mean squared error over the values whose mask entry is 1 (mask: 0/1 per value,
// n_active of them are 1): L = sum_b mask_b (pred_b - target_b)^2 / n_active, and dL/dpred
// 2 (pred_b - target_b) / n_active where the mask is 1, 0 elsewhere. With mask == nullptr
// (or n_active == n) it is mse_loss to the bit; with n_active == 0, L = 0 and grad = 0.
float masked_mse_loss(const float* pred, const float* target, const float* mask, int n_active,
                      int n, float* grad);

// Turns a gradient of a mean over `batch` columns (rows x batch, column-major) into that of
// the mean over the columns whose mask entry is 1: the others are set to 0, these scaled by
// batch / n_active (all set to 0 when n_active == 0). Nothing changes when mask == nullptr
// or n_active == batch.
void mask_columns(float* grad, int rows, int batch, const float* mask, int n_active);

// Per-sample L2 distance  e_b = ||a_b - c_b||_2  over columns of dim x batch;
// writes e (batch). Used by RND: loss = mean_b e_b (paper eqs. 8, 9).
void column_l2_distance(const float* a, const float* c, int dim, int batch, float* e);

// Backward of L = mean_b ||a_b - c_b||_2 w.r.t. a: writes dL/da (dim x batch), given e.
// Columns with e_b == 0 get zero gradient.
void column_l2_distance_mean_backward(const float* a, const float* c, const float* e, int dim,
                                      int batch, float* grad_a);

}  // namespace cimarl::nn
