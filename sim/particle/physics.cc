#include "sim/particle/physics.h"

namespace cimarl::sim::particle {

void add_contact_forces(const PhysicsParams& params, const WorldState& state, int begin, int end,
                        double* force_x, double* force_y) {
  const int m = state.num_envs;
  const double min_dist = params.agent_size + params.agent_size;
  const double k = params.contact_margin;
  // Beyond this distance the contact term is below kContactSkipBelow.
  const double skip_dist = min_dist - kContactSkipBelow * k;
  const double skip_dist2 = skip_dist * skip_dist;
  for (int a = 0; a < state.n_agents; ++a) {
    for (int b = a + 1; b < state.n_agents; ++b) {
      const double* ax = &state.agent_px[state.at(a, 0)];
      const double* ay = &state.agent_py[state.at(a, 0)];
      const double* bx = &state.agent_px[state.at(b, 0)];
      const double* by = &state.agent_py[state.at(b, 0)];
      double* fax = force_x + static_cast<size_t>(a) * m;
      double* fay = force_y + static_cast<size_t>(a) * m;
      double* fbx = force_x + static_cast<size_t>(b) * m;
      double* fby = force_y + static_cast<size_t>(b) * m;
      for (int e = begin; e < end; ++e) {
        const double dx = ax[e] - bx[e];
        const double dy = ay[e] - by[e];
        const double d2 = dx * dx + dy * dy;
        // Far pairs (the common case) cost a compare; coincident centres have no direction.
        if (d2 >= skip_dist2 || d2 == 0.0) continue;
        const double d = std::sqrt(d2);
        const double penetration = softplus(-(d - min_dist) / k) * k;
        const double fx = params.contact_force * dx / d * penetration;
        const double fy = params.contact_force * dy / d * penetration;
        fax[e] += fx;
        fay[e] += fy;
        fbx[e] -= fx;
        fby[e] -= fy;
      }
    }
  }
}

void integrate(const PhysicsParams& params, WorldState& state, int begin, int end,
               const double* force_x, const double* force_y) {
  const double keep = 1.0 - params.damping;
  const double dt = params.dt;
  const size_t first = static_cast<size_t>(begin);
  for (int agent = 0; agent < state.n_agents; ++agent) {
    const size_t row = state.at(agent, 0);
    double* px = &state.agent_px[row];
    double* py = &state.agent_py[row];
    double* vx = &state.agent_vx[row];
    double* vy = &state.agent_vy[row];
    const double* fx = force_x + row;
    const double* fy = force_y + row;
    for (size_t e = first; e < static_cast<size_t>(end); ++e) {
      vx[e] = vx[e] * keep + fx[e] * dt;
      vy[e] = vy[e] * keep + fy[e] * dt;
      px[e] += vx[e] * dt;
      py[e] += vy[e] * dt;
    }
  }
}

}  // namespace cimarl::sim::particle
