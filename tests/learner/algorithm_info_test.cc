// common/algorithm_info.h against the algorithms themselves: what the replay service is
// told of each (batches per round, the actors' action mode) is what the built one does.
#include "common/algorithm_info.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "learner/algorithm.h"
#include "nn/policy.h"

namespace cimarl {
namespace {

TEST(AlgorithmInfo, BatchesPerRoundMatchTheBuiltAlgorithm) {
  const TransitionLayout layout{3, 18, 5};
  for (const char* name : {"ddpg", "maddpg", "cimaddpg", "maac", "cimaac"}) {
    config::ExperimentConfig cfg;
    cfg.set_algorithm(name);
    cfg.set_scenario("simple_spread");
    cfg.mutable_train()->set_batch_size(32);
    cfg.mutable_curiosity()->set_enabled(std::string(name).rfind("ci", 0) == 0);
    const auto algo = make_algorithm(cfg, layout);
    EXPECT_EQ(batches_per_round(cfg, layout), algo->batches_per_round()) << name;
    EXPECT_EQ(algorithm_info(name).name, std::string(name));
  }
  EXPECT_EQ(action_mode_for("cimaac"), ActionMode::kCategorical);
  EXPECT_EQ(action_mode_for("cimaddpg"), ActionMode::kGumbelSoftmax);
}

TEST(AlgorithmInfo, UnknownNameListsTheKnownOnes) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("qmix");
  try {
    batches_per_round(cfg, TransitionLayout{3, 18, 5});
    FAIL() << "qmix accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "unknown algorithm 'qmix' (known: ddpg, maddpg, cimaddpg, maac, cimaac)");
  }
  EXPECT_THROW(make_algorithm(cfg, TransitionLayout{3, 18, 5}), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl
