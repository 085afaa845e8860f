// sparse_domain (paper Table II): 4 agents of radius 0.1 must pair up inside 2 target
// areas of radius 0.25; +1 per occupied area (two or more agents inside), +0.1 per
// half-occupied area (exactly one), -1 per agent pair closer than 0.2; episodes of 45.
#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/particle/observation.h"
#include "sim/particle/scenario.h"

namespace cimarl::sim::particle {

namespace {

constexpr int kAgents = 4;
constexpr int kAreas = 2;
constexpr double kAgentSize = 0.1;
constexpr double kAreaRadius = 0.25;
constexpr double kAreaCentreRange = 0.8;  // centres uniform in [-0.8, 0.8]^2
constexpr double kMinAreaSeparation = 0.8;

class SparseDomainScenario final : public Scenario {
 public:
  SparseDomainScenario() {
    layout_.name = "sparse_domain";
    layout_.n_agents = kAgents;
    layout_.n_landmarks = kAreas;
    layout_.agent_size = kAgentSize;
    layout_.landmark_size = kAreaRadius;
    layout_.obs_dim = relative_observation_dim(kAgents, kAreas, 0);
    layout_.episode_length = 45;
    layout_.metric_names = {"coverage", "distance"};
  }

  const ScenarioLayout& layout() const override { return layout_; }

  void reset(WorldState& state, int env, Rng& rng) const override {
    for (int a = 0; a < kAgents; ++a) {
      const size_t i = state.at(a, env);
      state.agent_px[i] = rng.uniform(-1.0, 1.0);
      state.agent_py[i] = rng.uniform(-1.0, 1.0);
      state.agent_vx[i] = 0.0;
      state.agent_vy[i] = 0.0;
    }
    // Redraw both centres until they are far enough apart (expected ~1.6 draws).
    double cx[kAreas], cy[kAreas];
    do {
      for (int k = 0; k < kAreas; ++k) {
        cx[k] = rng.uniform(-kAreaCentreRange, kAreaCentreRange);
        cy[k] = rng.uniform(-kAreaCentreRange, kAreaCentreRange);
      }
    } while (std::hypot(cx[0] - cx[1], cy[0] - cy[1]) < kMinAreaSeparation);
    for (int k = 0; k < kAreas; ++k) {
      state.landmark_px[state.at(k, env)] = cx[k];
      state.landmark_py[state.at(k, env)] = cy[k];
    }
  }

  void observe(const WorldState& state, int begin, int end, float* obs) const override {
    write_relative_observations<kAgents, kAreas, 0>(state, begin, end, obs);
  }

  void reward(const WorldState& state, int begin, int end, double* reward) const override {
    const size_t m = static_cast<size_t>(state.num_envs);
    const double* px = state.agent_px.data();
    const double* py = state.agent_py.data();
    const double* lx = state.landmark_px.data();
    const double* ly = state.landmark_py.data();
    for (size_t e = static_cast<size_t>(begin); e < static_cast<size_t>(end); ++e) {
      double shared = 0.0;
      for (int k = 0; k < kAreas; ++k) {
        double inside = 0.0;
        for (int a = 0; a < kAgents; ++a) {
          const double dx = px[a * m + e] - lx[k * m + e];
          const double dy = py[a * m + e] - ly[k * m + e];
          inside += std::sqrt(dx * dx + dy * dy) < kAreaRadius ? 1.0 : 0.0;
        }
        shared += inside >= 2.0 ? 1.0 : (inside == 1.0 ? 0.1 : 0.0);
      }
      for (int a = 0; a < kAgents; ++a) {
        for (int b = a + 1; b < kAgents; ++b) {
          const double dx = px[a * m + e] - px[b * m + e];
          const double dy = py[a * m + e] - py[b * m + e];
          shared -= std::sqrt(dx * dx + dy * dy) < 2 * kAgentSize ? 1.0 : 0.0;
        }
      }
      for (int a = 0; a < kAgents; ++a) reward[a * m + e] = shared;
    }
  }

  // coverage: occupied areas; distance: per area, the distances of its two nearest agents.
  void metrics(const WorldState& state, int env, double* out) const override {
    double occupied = 0.0;
    double distance = 0.0;
    for (int k = 0; k < kAreas; ++k) {
      double dist[kAgents];
      int inside = 0;
      for (int a = 0; a < kAgents; ++a) {
        const double dx = state.agent_px[state.at(a, env)] - state.landmark_px[state.at(k, env)];
        const double dy = state.agent_py[state.at(a, env)] - state.landmark_py[state.at(k, env)];
        dist[a] = std::sqrt(dx * dx + dy * dy);
        inside += dist[a] < kAreaRadius ? 1 : 0;
      }
      std::partial_sort(dist, dist + 2, dist + kAgents);
      distance += dist[0] + dist[1];
      occupied += inside >= 2 ? 1.0 : 0.0;
    }
    out[0] = occupied;
    out[1] = distance;
  }

 private:
  ScenarioLayout layout_;
};

}  // namespace

std::unique_ptr<Scenario> make_sparse_domain_scenario() {
  return std::make_unique<SparseDomainScenario>();
}

}  // namespace cimarl::sim::particle
