// The mutable state of a batch of particle worlds, structure-of-arrays over the batch so
// that loops over environments vectorize: element (entity, env) is at entity * num_envs + env.
#pragma once

#include <cstddef>
#include <vector>

namespace cimarl::sim::particle {

struct WorldState {
  WorldState() = default;
  WorldState(int num_envs, int n_agents, int n_landmarks);

  size_t at(int entity, int env) const {
    return static_cast<size_t>(entity) * static_cast<size_t>(num_envs) + static_cast<size_t>(env);
  }

  int num_envs = 0;
  int n_agents = 0;
  int n_landmarks = 0;  // landmarks or target areas: fixed, never colliding
  std::vector<double> agent_px, agent_py, agent_vx, agent_vy;  // [agent][env]
  std::vector<double> landmark_px, landmark_py;                // [landmark][env]
};

}  // namespace cimarl::sim::particle
