// Times forward+backward of the actor and critic MLP shapes at the training batch size.
// Usage: mlp_timing [iterations]   (default 2000). Prints ms per call and GFLOP/s, counting
// 2 * in * out * batch floating-point operations per GEMM.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "common/random.h"
#include "nn/mlp.h"

namespace {

using cimarl::Rng;
using cimarl::nn::Mlp;
using cimarl::nn::MlpShape;
using cimarl::nn::MlpWorkspace;

struct Timing {
  double ms = 0.0;
  double gflops = 0.0;
};

// Median over `repeats` runs of the mean time of `iterations` calls of fn.
template <typename Fn>
double median_ms(Fn&& fn, int iterations, int repeats) {
  std::vector<double> ms;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < iterations; ++i) fn();
    const auto stop = std::chrono::steady_clock::now();
    ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count() / iterations);
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

void time_shape(const char* name, const MlpShape& shape, int batch, int iterations) {
  const Mlp mlp(shape);
  Rng rng(1);
  std::vector<float> params(mlp.num_params()), grads(mlp.num_params(), 0.0f);
  mlp.init(params.data(), rng);
  std::vector<float> x(static_cast<size_t>(shape.input) * batch);
  std::vector<float> grad_out(static_cast<size_t>(shape.output) * batch);
  std::vector<float> grad_x(x.size());
  for (auto& v : x) v = static_cast<float>(rng.normal());
  for (auto& v : grad_out) v = static_cast<float>(rng.normal());
  MlpWorkspace ws(shape, batch);

  // FLOPs of the GEMMs: forward W x per layer; backward dW per layer, W^T delta for layers
  // above the first, and for the first only when grad_x is requested.
  double forward_flops = 0.0, grad_w_flops = 0.0, grad_in_flops = 0.0, grad_x_flops = 0.0;
  for (int l = 0; l < shape.num_layers(); ++l) {
    const double gemm = 2.0 * shape.layer_in(l) * shape.layer_out(l) * batch;
    forward_flops += gemm;
    grad_w_flops += gemm;
    (l == 0 ? grad_x_flops : grad_in_flops) += gemm;
  }

  const int repeats = 7;
  auto forward = [&] { mlp.forward(params.data(), x.data(), batch, ws); };
  auto forward_backward = [&] {
    forward();
    mlp.backward(params.data(), x.data(), grad_out.data(), ws, grads.data(), nullptr);
  };
  auto forward_backward_x = [&] {
    forward();
    mlp.backward(params.data(), x.data(), grad_out.data(), ws, grads.data(), grad_x.data());
  };
  auto input_only = [&] {
    forward();
    mlp.backward(params.data(), x.data(), grad_out.data(), ws, nullptr, grad_x.data());
  };
  for (int i = 0; i < iterations / 10; ++i) forward_backward_x();  // warm-up

  auto report = [&](const char* what, double ms, double flops) {
    std::printf("%-8s %-28s %8.4f ms %8.1f GFLOP/s\n", name, what, ms, flops / (ms * 1e6));
  };
  report("forward", median_ms(forward, iterations, repeats), forward_flops);
  report("forward+backward(params)", median_ms(forward_backward, iterations, repeats),
         forward_flops + grad_w_flops + grad_in_flops);
  report("forward+backward(params,x)", median_ms(forward_backward_x, iterations, repeats),
         forward_flops + grad_w_flops + grad_in_flops + grad_x_flops);
  report("forward+backward(x only)", median_ms(input_only, iterations, repeats),
         forward_flops + grad_in_flops + grad_x_flops);
}

}  // namespace

int main(int argc, char** argv) {
  const int iterations = argc > 1 ? std::max(1, std::atoi(argv[1])) : 2000;
  const int batch = 1024;
  MlpShape critic;
  critic.input = 69;
  critic.hidden = {64, 64};
  critic.output = 1;
  MlpShape actor;
  actor.input = 18;
  actor.hidden = {64, 64};
  actor.output = 5;
  std::printf("batch %d, %d iterations x 7 repeats (median)\n", batch, iterations);
  time_shape("critic", critic, batch, iterations);
  time_shape("actor", actor, batch, iterations);
  return 0;
}
