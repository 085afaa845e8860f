// sparse_spread (paper Table I): simple_spread's world and observations with a sparse
// reward, in one of the variants of docs/spec/tasks.md (env.reward_variant):
//   team              shared: +1 per covered landmark (nearest agent's centre < 0.1),
//                     -1 per agent pair closer than 0.3 (each pair once)
//   individual        agent i: +1 while its centre is within 0.1 of any landmark,
//                     -1 for each other agent closer than 0.3
//   individual_touch  as individual, with the reach radius agent.size + landmark.size = 0.2
// No distance term and no early end in any variant; the metrics do not depend on it.
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "sim/particle/scenarios/simple_spread.h"

namespace cimarl::sim::particle {

namespace {

enum class SpreadReward { kTeam, kIndividual, kIndividualTouch };

class SparseSpreadScenario final : public SimpleSpreadScenario {
 public:
  explicit SparseSpreadScenario(SpreadReward variant) : variant_(variant) {
    layout_.name = "sparse_spread";
  }

  void reward(const WorldState& state, int begin, int end, double* reward) const override {
    if (variant_ == SpreadReward::kTeam) {
      team_reward(state, begin, end, reward);
    } else {
      individual_reward(state, begin, end, reward,
                        variant_ == SpreadReward::kIndividual ? kCoveredBelow
                                                              : kAgentSize + layout_.landmark_size);
    }
  }

 private:
  static void team_reward(const WorldState& state, int begin, int end, double* reward) {
    const size_t m = static_cast<size_t>(state.num_envs);
    SpreadTerms terms;
    for (size_t first = static_cast<size_t>(begin); first < static_cast<size_t>(end);
         first += SpreadTerms::kChunk) {
      const size_t count = std::min<size_t>(SpreadTerms::kChunk, static_cast<size_t>(end) - first);
      spread_terms(state, first, count, terms);
      for (size_t e = 0; e < count; ++e) {
        double shared = 0.0;
        for (const auto& landmark : terms.nearest) {
          shared += landmark[e] < kCoveredBelow ? 1.0 : 0.0;
        }
        shared -= terms.pair_hit[0][e] + terms.pair_hit[1][e] + terms.pair_hit[2][e];
        for (int a = 0; a < kAgents; ++a) reward[a * m + first + e] = shared;
      }
    }
  }

  // r_i = [min_l |p_i - p_l| < reach] - #{j != i : |p_j - p_i| < 0.3}.
  static void individual_reward(const WorldState& state, int begin, int end, double* reward,
                                double reach) {
    const size_t m = static_cast<size_t>(state.num_envs);
    SpreadTerms terms;
    // Pair (0,1) is index 0, (0,2) index 1, (1,2) index 2: agent a's pairs.
    static constexpr int kPairsOf[kAgents][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (size_t first = static_cast<size_t>(begin); first < static_cast<size_t>(end);
         first += SpreadTerms::kChunk) {
      const size_t count = std::min<size_t>(SpreadTerms::kChunk, static_cast<size_t>(end) - first);
      spread_terms(state, first, count, terms);
      for (int a = 0; a < kAgents; ++a) {
        for (size_t e = 0; e < count; ++e) {
          const size_t i = a * m + first + e;
          bool reached = false;
          for (int l = 0; l < kLandmarks; ++l) {
            const double dx = state.agent_px[i] - state.landmark_px[l * m + first + e];
            const double dy = state.agent_py[i] - state.landmark_py[l * m + first + e];
            reached = reached || std::sqrt(dx * dx + dy * dy) < reach;
          }
          reward[i] = (reached ? 1.0 : 0.0) - terms.pair_hit[kPairsOf[a][0]][e] -
                      terms.pair_hit[kPairsOf[a][1]][e];
        }
      }
    }
  }

  SpreadReward variant_;
};

}  // namespace

std::unique_ptr<Scenario> make_sparse_spread_scenario(const std::string& variant) {
  if (variant.empty() || variant == "team") {
    return std::make_unique<SparseSpreadScenario>(SpreadReward::kTeam);
  }
  if (variant == "individual") {
    return std::make_unique<SparseSpreadScenario>(SpreadReward::kIndividual);
  }
  if (variant == "individual_touch") {
    return std::make_unique<SparseSpreadScenario>(SpreadReward::kIndividualTouch);
  }
  throw std::invalid_argument("field env.reward_variant = '" + variant +
                              "': unknown for sparse_spread (known: team, individual, "
                              "individual_touch)");
}

}  // namespace cimarl::sim::particle
