// The hot path does not allocate (tests/support/count_allocations.h counts).
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"
#include "nn/functions.h"
#include "nn/mlp.h"
#include "nn/optim.h"
#include "tests/support/count_allocations.h"

namespace cimarl::nn {
namespace {

using cimarl::test_support::allocations_during;

TEST(NoAllocationTest, InterposerCountsAllocations) {
  EXPECT_GT(allocations_during([] { delete[] new std::vector<float>[ 3 ]; }), 0);
}

TEST(NoAllocationTest, ForwardBackwardAndUpdatesDoNotAllocate) {
  // The agreed shapes at the training batch, and a smaller batch in the same workspace.
  for (const int input : {18, 69, 76}) {
    MlpShape shape;
    shape.input = input;
    shape.hidden = {64, 64};
    shape.output = input == 18 ? 5 : 1;
    const Mlp mlp(shape);
    Rng rng(1);
    std::vector<float> params(mlp.num_params()), grads(mlp.num_params(), 0.0f);
    std::vector<float> target(mlp.num_params(), 0.0f);
    mlp.init(params.data(), rng);
    const int max_batch = 1024;
    std::vector<float> x(static_cast<size_t>(input) * max_batch, 0.5f), grad_x(x.size());
    std::vector<float> grad_out(static_cast<size_t>(shape.output) * max_batch, 0.1f);
    std::vector<float> y(grad_out.size()), probs(grad_out.size());
    MlpWorkspace ws(shape, max_batch);
    Adam adam(mlp.num_params(), AdamOptions{});
    for (const int batch : {1024, 1000, 37, 1}) {
      SCOPED_TRACE(testing::Message() << "input " << input << " batch " << batch);
      const long count = allocations_during([&] {
        mlp.forward(params.data(), x.data(), batch, ws);
        mlp.backward(params.data(), x.data(), grad_out.data(), ws, grads.data(), grad_x.data());
        mlp.backward(params.data(), x.data(), grad_out.data(), ws, nullptr, grad_x.data());
        mlp.backward(params.data(), x.data(), grad_out.data(), ws, grads.data(), nullptr);
        clip_grad_norm(grads.data(), mlp.num_params(), 0.5f);
        adam.step(params.data(), grads.data());
        polyak_update(target.data(), params.data(), mlp.num_params(), 0.01f);
        softmax(ws.output().data(), shape.output, batch, probs.data());
        gumbel_softmax(ws.output().data(), shape.output, batch, 1.0f, rng, probs.data());
        softmax_backward(probs.data(), grad_out.data(), shape.output, batch, 1.0f, y.data());
        mse_loss(ws.output().data(), grad_out.data(), shape.output * batch, y.data());
      });
      EXPECT_EQ(count, 0);
    }
  }
}

}  // namespace
}  // namespace cimarl::nn
