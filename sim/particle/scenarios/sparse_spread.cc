// sparse_spread (paper Table I): simple_spread's world and observations with a sparse
// reward: +1 per covered landmark, -1 per agent pair closer than 0.3 (counted once).
#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/particle/scenarios/simple_spread.h"

namespace cimarl::sim::particle {

namespace {

class SparseSpreadScenario final : public SimpleSpreadScenario {
 public:
  SparseSpreadScenario() { layout_.name = "sparse_spread"; }

  void reward(const WorldState& state, int begin, int end, double* reward) const override {
    const size_t m = static_cast<size_t>(state.num_envs);
    SpreadTerms terms;
    for (size_t first = static_cast<size_t>(begin); first < static_cast<size_t>(end);
         first += SpreadTerms::kChunk) {
      const size_t count = std::min<size_t>(SpreadTerms::kChunk, static_cast<size_t>(end) - first);
      spread_terms(state, first, count, terms);
      for (size_t e = 0; e < count; ++e) {
        double shared = 0.0;
        for (int l = 0; l < kLandmarks; ++l)
          shared += terms.nearest[l][e] < kCoveredBelow ? 1.0 : 0.0;
        shared -= terms.pair_hit[0][e] + terms.pair_hit[1][e] + terms.pair_hit[2][e];
        for (int a = 0; a < kAgents; ++a) reward[a * m + first + e] = shared;
      }
    }
  }
};

}  // namespace

std::unique_ptr<Scenario> make_sparse_spread_scenario() {
  return std::make_unique<SparseSpreadScenario>();
}

}  // namespace cimarl::sim::particle
