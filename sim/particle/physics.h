// Particle physics of the multi-agent particle environment (MPE), as in docs/spec/tasks.md:
// agents are colliding discs of mass 1 pushed by their action force and soft contacts;
// landmarks never move and never collide.
#pragma once

#include <cmath>

#include "sim/particle/world_state.h"

namespace cimarl::sim::particle {

struct PhysicsParams {
  double dt = 0.1;
  double damping = 0.25;
  double contact_force = 100.0;
  double contact_margin = 0.001;
  double sensitivity = 5.0;  // force = sensitivity * (a[1] - a[2], a[3] - a[4])
  double agent_size = 0.15;  // radius of every agent
};

// Actions per agent: a[0] no-op, a[1] +x, a[2] -x, a[3] +y, a[4] -y.
constexpr int kActionDim = 5;

// log(1 + exp(x)) without overflow, as numpy.logaddexp(0, x) computes it.
inline double softplus(double x) {
  return x > 0.0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x));
}

// Contact penetration term below which a pair is skipped: exp(-60) * margin * force is
// ~1e-27, under double precision relevance next to action forces of order 1.
constexpr double kContactSkipBelow = -60.0;

// Writes each agent's action force for envs [begin, end) into force_x/force_y
// ([agent][env]); actions are [agent][num_envs][kActionDim] (float or double).
template <typename Action>
void set_action_forces(const PhysicsParams& params, const WorldState& state, const Action* actions,
                       int begin, int end, double* force_x, double* force_y) {
  const int m = state.num_envs;
  for (int agent = 0; agent < state.n_agents; ++agent) {
    const Action* a = actions + static_cast<size_t>(agent) * m * kActionDim;
    double* fx = force_x + static_cast<size_t>(agent) * m;
    double* fy = force_y + static_cast<size_t>(agent) * m;
    for (int e = begin; e < end; ++e) {
      const Action* ae = a + static_cast<size_t>(e) * kActionDim;
      fx[e] = (static_cast<double>(ae[1]) - static_cast<double>(ae[2])) * params.sensitivity;
      fy[e] = (static_cast<double>(ae[3]) - static_cast<double>(ae[4])) * params.sensitivity;
    }
  }
}

// Adds the contact force of every agent pair (a < b, in index order, as the reference)
// to force_x/force_y for envs [begin, end).
void add_contact_forces(const PhysicsParams& params, const WorldState& state, int begin, int end,
                        double* force_x, double* force_y);

// Damps, applies the total force and moves every agent, in the reference's order:
// v *= 1 - damping; v += F * dt; p += v * dt.
void integrate(const PhysicsParams& params, WorldState& state, int begin, int end,
               const double* force_x, const double* force_y);

// One physics step of envs [begin, end) with forces already holding the action forces
// (they are overwritten by the total forces).
inline void step_physics(const PhysicsParams& params, WorldState& state, int begin, int end,
                         double* force_x, double* force_y) {
  add_contact_forces(params, state, begin, end, force_x, force_y);
  integrate(params, state, begin, end, force_x, force_y);
}

}  // namespace cimarl::sim::particle
