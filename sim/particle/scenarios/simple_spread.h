// simple_spread (the dense reference task of MPE) and what sparse_spread shares with it:
// 3 agents of radius 0.15 and 3 landmarks, starting uniform in [-1, 1]^2, episodes of 25.
#pragma once

#include <cstddef>
#include <memory>

#include "sim/particle/scenario.h"

namespace cimarl::sim::particle {

struct SimpleSpreadOptions {
  // The reference MPE counts every agent as colliding with itself (-1 per agent per step);
  // on only to reproduce its recorded rewards.
  bool count_self_collisions = false;
};

class SimpleSpreadScenario : public Scenario {
 public:
  static constexpr int kAgents = 3;
  static constexpr int kLandmarks = 3;
  static constexpr double kAgentSize = 0.15;
  static constexpr double kCoveredBelow = 0.1;  // a landmark's nearest agent closer: covered

  explicit SimpleSpreadScenario(const SimpleSpreadOptions& options = {});

  const ScenarioLayout& layout() const override { return layout_; }
  void reset(WorldState& state, int env, Rng& rng) const override;
  void observe(const WorldState& state, int begin, int end, float* obs) const override;
  void reward(const WorldState& state, int begin, int end, double* reward) const override;
  // coverage: landmarks whose nearest agent is closer than 0.1; distance: sum over
  // landmarks of the distance to the nearest agent.
  void metrics(const WorldState& state, int env, double* out) const override;

 protected:
  // Per env of a chunk: each landmark's nearest agent distance and, per agent pair
  // (0,1), (0,2), (1,2), 1 when the pair collides.
  struct SpreadTerms {
    static constexpr size_t kChunk = 64;
    double nearest[kLandmarks][kChunk];
    double pair_hit[3][kChunk];
  };
  // The terms of envs [begin, begin + count), count <= kChunk.
  static void spread_terms(const WorldState& state, size_t begin, size_t count, SpreadTerms& terms);

  ScenarioLayout layout_;

 private:
  SimpleSpreadOptions options_;
};

std::unique_ptr<Scenario> make_simple_spread_scenario(const SimpleSpreadOptions& options);

// Agents j whose centre is closer to agent i's than the sum of radii, counting i itself
// when include_self is set (the reference's `collisions` benchmark value).
int agent_collisions(const WorldState& state, int env, int agent, double agent_size,
                     bool include_self);

}  // namespace cimarl::sim::particle
