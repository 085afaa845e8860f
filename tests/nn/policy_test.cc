// PolicySet's action modes: MAAC's categorical actors act one-hot (a sample, or the argmax
// without exploration); the default stays a soft Gumbel-softmax.
#include "nn/policy.h"

#include <algorithm>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "common/random.h"
#include "nn/mlp.h"

namespace cimarl {
namespace {

TEST(PolicySetActionMode, CategoricalActsOneHotAndDefaultStaysSoft) {
  EXPECT_EQ(action_mode_for("maac"), ActionMode::kCategorical);
  EXPECT_EQ(action_mode_for("maddpg"), ActionMode::kGumbelSoftmax);
  PolicyShape cat{2, 6, 5, 16, 2, ActionMode::kCategorical};
  PolicyShape soft{2, 6, 5, 16, 2};
  EXPECT_EQ(soft.action_mode, ActionMode::kGumbelSoftmax);
  PolicySet pc(cat, 200), psoft(soft, 200);
  Rng init(5);
  pc.init(init);
  psoft.block() = pc.block();
  std::vector<float> obs(2 * 200 * 6), act(2 * 200 * 5), logits(2 * 200 * 5);
  for (auto& v : obs) v = static_cast<float>(init.uniform(-1, 1));
  Rng rng(6);
  for (bool explore : {true, false}) {
    pc.act(obs.data(), 200, explore, 1.0f, rng, act.data());
    int differs_from_argmax = 0;
    for (int i = 0; i < 2; ++i) {
      nn::MlpWorkspace ws(pc.actor().shape(), 200);
      pc.actor().forward(pc.params(i), obs.data() + i * 200 * 6, 200, ws);
      for (int b = 0; b < 200; ++b) {
        const float* y = act.data() + (i * 200 + b) * 5;
        const float* z = ws.output().data() + b * 5;
        EXPECT_FLOAT_EQ(std::accumulate(y, y + 5, 0.0f), 1.0f);
        EXPECT_EQ(std::count(y, y + 5, 1.0f), 1);
        differs_from_argmax += (std::max_element(y, y + 5) - y) != (std::max_element(z, z + 5) - z);
      }
    }
    if (explore) {
      EXPECT_GT(differs_from_argmax, 0) << "exploring samples, not only the argmax";
    } else {
      EXPECT_EQ(differs_from_argmax, 0);
    }
  }
  psoft.act(obs.data(), 200, true, 1.0f, rng, act.data());
  EXPECT_LT(std::count(act.begin(), act.end(), 1.0f), 10) << "the default stays soft";
}

}  // namespace
}  // namespace cimarl
