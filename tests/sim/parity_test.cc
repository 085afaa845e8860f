// Parity with the original Python MPE, in the library: replay the recorded episodes.
#include <gtest/gtest.h>

#include "sim/particle/reference_replay.h"

namespace cimarl::sim::particle {
namespace {

TEST(Parity, SimpleSpreadMatchesRecordedReference) {
  const auto cases = load_reference(CIMARL_SHARED_DIR "/testdata/mpe_simple_spread_reference.json");
  ASSERT_EQ(cases.size(), 24u);
  const auto reports = replay_reference(cases);
  for (size_t c = 0; c < reports.size(); ++c) {
    const CaseReport& r = reports[c];
    EXPECT_EQ(r.steps, 25) << c;
    // The state and rewards are double in both: only rounding-order differences remain.
    EXPECT_LE(r.pos, 1e-12) << c;
    EXPECT_LE(r.vel, 1e-12) << c;
    EXPECT_LE(r.reward, 1e-12) << c;
    EXPECT_LE(r.sum_min_dist, 1e-12) << c;
    // Observations are float: half an ulp of values below 4.
    EXPECT_LE(r.obs, 2.5e-7) << c;
    EXPECT_EQ(r.count_mismatches, 0) << c;
  }
}

}  // namespace
}  // namespace cimarl::sim::particle
