// A particle scenario: the immutable layout and rules of a task (how episodes start, what
// agents observe, how they are rewarded, what is measured), kept apart from the world
// state and the physics. Adding a scenario is one file in scenarios/ plus one line in
// scenario_registry.cc.
#pragma once

#include <string>
#include <vector>

#include "common/random.h"
#include "sim/particle/physics.h"
#include "sim/particle/world_state.h"

namespace cimarl::sim::particle {

struct ScenarioLayout {
  std::string name;
  int n_agents = 0;
  int n_landmarks = 0;          // landmarks or target areas
  double agent_size = 0.15;     // radius of every agent (movable, colliding)
  double landmark_size = 0.05;  // radius of landmarks / target areas (fixed, not colliding)
  // For drawing (VectorEnv::scene): landmarks are areas agents gather in, or points an agent
  // covers when its centre is within landmark_reach of them.
  bool landmarks_are_areas = false;
  double landmark_reach = 0.0;
  int obs_dim = 0;
  int episode_length = 0;
  std::vector<std::string> metric_names;
};

class Scenario {
 public:
  virtual ~Scenario() = default;

  virtual const ScenarioLayout& layout() const = 0;

  // Draws the initial state of env `env` from `rng` (agents at rest).
  virtual void reset(WorldState& state, int env, Rng& rng) const = 0;

  // Writes the observations of envs [begin, end) into obs [agent][num_envs][obs_dim].
  virtual void observe(const WorldState& state, int begin, int end, float* obs) const = 0;

  // Writes each agent's reward for the state reached this step, envs [begin, end),
  // into reward [agent][num_envs].
  virtual void reward(const WorldState& state, int begin, int end, double* reward) const = 0;

  // Writes the metrics of env `env`'s current state into out[metric].
  virtual void metrics(const WorldState& state, int env, double* out) const = 0;

  PhysicsParams physics() const {
    PhysicsParams params;
    params.agent_size = layout().agent_size;
    return params;
  }
};

}  // namespace cimarl::sim::particle
