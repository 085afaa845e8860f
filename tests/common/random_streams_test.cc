// The stream ids of common/random_streams.h: none repeats over many workers, incarnations,
// environments and agents; the single-process ids are the ones recorded runs used.
#include "common/random_streams.h"

#include <cstdint>
#include <stdexcept>
#include <unordered_set>

#include <gtest/gtest.h>

namespace cimarl {
namespace {

TEST(RandomStreams, NoTwoPurposesShareAnId) {
  std::unordered_set<uint64_t> seen;
  size_t expected = 0;
  auto add = [&](uint64_t id) {
    ++expected;
    seen.insert(id);
  };
  for (uint64_t id :
       {streams::kActorInit, streams::kIntrinsicInit, streams::kRndInit, streams::kTrainerSample,
        streams::kReplaySample, streams::kPeriodicEval, streams::kEvalBase - 1}) {
    add(id);
  }
  for (uint64_t i = 0; i < streams::kMaxAgents; ++i) add(streams::agent(i));
  for (uint64_t e = 0; e < 100000; ++e) add(streams::kEvalBase + e);
  // Every env of the first workers and incarnations, and a few far ones.
  for (uint64_t w : {0, 1, 2, 3, 4, 7, 8, 15, 16, 255, 256, 257, 4096, 65535}) {
    for (uint64_t inc : {0, 1, 2, 255, 256, 65535}) {
      add(streams::rollout(w, inc));
      for (uint64_t k = 0; k < streams::kMaxEnvsPerWorker; ++k) {
        add(streams::env_base(w, inc) + k);
      }
    }
  }
  EXPECT_EQ(seen.size(), expected);
}

// `cimarl train` and worker 0's first incarnation keep the ids every earlier version used.
TEST(RandomStreams, SingleProcessIdsAreTheRecordedOnes) {
  EXPECT_EQ(streams::env_base(0, 0), 0u);
  EXPECT_EQ(streams::rollout(0, 0), 0x4001u);
  EXPECT_EQ(streams::agent(0), 0x2000u);
  EXPECT_EQ(streams::kActorInit, 0x1001u);
  EXPECT_EQ(streams::kEvalBase, uint64_t{1} << 48);
  // The old layout's collisions: worker 4's env 97 was stream 0x1001, worker 8's env 192 0x2000.
  EXPECT_NE(streams::env_base(4, 0) + 97, streams::kActorInit);
  EXPECT_NE(streams::env_base(8, 0) + 192, streams::agent(0));
}

TEST(RandomStreams, RefusesIdsTheLayoutCannotHold) {
  EXPECT_THROW(streams::env_base(65536, 0), std::out_of_range);
  EXPECT_THROW(streams::rollout(0, 65536), std::out_of_range);
  EXPECT_THROW(streams::agent(streams::kMaxAgents), std::out_of_range);
}

}  // namespace
}  // namespace cimarl
