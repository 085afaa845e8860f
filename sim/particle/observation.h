// The observation layout shared by the particle scenarios: for agent i, own velocity (2),
// own position (2), each landmark's position relative to i (2 each), each other agent's
// position relative to i in index order (2 each), then `trailing_zeros` zeros.
#pragma once

#include <cstddef>

#include "sim/particle/world_state.h"

namespace cimarl::sim::particle {

inline int relative_observation_dim(int n_agents, int n_landmarks, int trailing_zeros) {
  return 4 + 2 * n_landmarks + 2 * (n_agents - 1) + trailing_zeros;
}

// Writes observations of envs [begin, end) into obs [agent][num_envs][obs_dim]; the counts
// are compile-time so that each env's row is one unrolled run of stores.
template <int kAgents, int kLandmarks, int kTrailingZeros>
void write_relative_observations(const WorldState& state, int begin, int end, float* obs) {
  constexpr int kDim = 4 + 2 * kLandmarks + 2 * (kAgents - 1) + kTrailingZeros;
  const size_t m = static_cast<size_t>(state.num_envs);
  const double* px = state.agent_px.data();
  const double* py = state.agent_py.data();
  const double* vx = state.agent_vx.data();
  const double* vy = state.agent_vy.data();
  const double* lx = state.landmark_px.data();
  const double* ly = state.landmark_py.data();
  for (int i = 0; i < kAgents; ++i) {
    for (size_t e = static_cast<size_t>(begin); e < static_cast<size_t>(end); ++e) {
      float row[kDim] = {};
      const size_t self = i * m + e;
      row[0] = static_cast<float>(vx[self]);
      row[1] = static_cast<float>(vy[self]);
      row[2] = static_cast<float>(px[self]);
      row[3] = static_cast<float>(py[self]);
      for (int k = 0; k < kLandmarks; ++k) {
        row[4 + 2 * k] = static_cast<float>(lx[k * m + e] - px[self]);
        row[5 + 2 * k] = static_cast<float>(ly[k * m + e] - py[self]);
      }
      int slot = 4 + 2 * kLandmarks;
      for (int j = 0; j < kAgents; ++j) {
        if (j == i) continue;
        row[slot++] = static_cast<float>(px[j * m + e] - px[self]);
        row[slot++] = static_cast<float>(py[j * m + e] - py[self]);
      }
      float* out = obs + self * kDim;
      for (int c = 0; c < kDim; ++c) out[c] = row[c];
    }
  }
}

}  // namespace cimarl::sim::particle
