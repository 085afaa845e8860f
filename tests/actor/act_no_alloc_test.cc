// Acting does not allocate, on one thread or several (the worker acts every env step).
#include <vector>

#include <gtest/gtest.h>

#include "common/thread_pool.h"
#include "nn/policy.h"
#include "tests/support/count_allocations.h"

namespace cimarl {
namespace {

using test_support::allocations_during;

TEST(ActNoAllocation, InterposerCountsAllocations) {
  EXPECT_GT(allocations_during([] { delete[] new std::vector<float>[ 3 ]; }), 0);
}

TEST(ActNoAllocation, ActingWithAndWithoutAPoolDoesNotAllocate) {
  for (const ActionMode mode : {ActionMode::kGumbelSoftmax, ActionMode::kCategorical}) {
    PolicyShape shape{3, 18, 5, 64, 2};
    shape.action_mode = mode;
    const int envs = 64;
    PolicySet policy(shape, envs, 2);
    Rng rng(3);
    policy.init(rng);
    ThreadPool pool(2);
    std::vector<float> obs(3 * envs * 18, 0.2f), actions(3 * envs * 5);
    for (const bool explore : {true, false}) {
      for (ThreadPool* p : {static_cast<ThreadPool*>(nullptr), &pool}) {
        policy.act(obs.data(), envs, explore, 1.0f, rng, actions.data(), p);  // warm up
        EXPECT_EQ(allocations_during([&] {
                    policy.act(obs.data(), envs, explore, 1.0f, rng, actions.data(), p);
                    policy.act(obs.data(), 37, explore, 1.0f, rng, actions.data(), p);
                  }),
                  0)
            << "explore " << explore << ", pool " << (p != nullptr);
      }
    }
  }
}

}  // namespace
}  // namespace cimarl
