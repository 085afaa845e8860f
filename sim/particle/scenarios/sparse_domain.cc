// sparse_domain (paper Table II): 4 agents of radius 0.1 must pair up inside 2 target
// areas of radius 0.25; episodes of 45. Reward variants (env.reward_variant):
//   team        shared: +1 per occupied area (two or more agents inside), +0.1 per
//               half-occupied area (exactly one), -1 per agent pair closer than 0.2
//   individual  agent i: +1 while inside an occupied area, +0.1 while alone inside an
//               area, -1 for each other agent closer than 0.2
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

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
  explicit SparseDomainScenario(bool individual) : individual_(individual) {
    layout_.name = "sparse_domain";
    layout_.n_agents = kAgents;
    layout_.n_landmarks = kAreas;
    layout_.agent_size = kAgentSize;
    layout_.landmark_size = kAreaRadius;
    layout_.landmarks_are_areas = true;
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
    if (individual_) {
      individual_reward(state, begin, end, reward);
      return;
    }
    const size_t m = static_cast<size_t>(state.num_envs);
    for (size_t e = static_cast<size_t>(begin); e < static_cast<size_t>(end); ++e) {
      const Occupancy o = occupancy(state, e);
      double shared = 0.0;
      for (const int inside : o.inside) {
        shared += inside >= 2 ? 1.0 : (inside == 1 ? 0.1 : 0.0);
      }
      for (int a = 0; a < kAgents; ++a) {
        for (int b = a + 1; b < kAgents; ++b) shared -= collide(state, e, a, b) ? 1.0 : 0.0;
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
  // Which agents are inside which area of env e, and how many per area.
  struct Occupancy {
    bool in[kAreas][kAgents];
    int inside[kAreas];
  };
  static Occupancy occupancy(const WorldState& state, size_t e) {
    const size_t m = static_cast<size_t>(state.num_envs);
    Occupancy o{};
    for (int k = 0; k < kAreas; ++k) {
      for (int a = 0; a < kAgents; ++a) {
        const double dx = state.agent_px[a * m + e] - state.landmark_px[k * m + e];
        const double dy = state.agent_py[a * m + e] - state.landmark_py[k * m + e];
        o.in[k][a] = std::sqrt(dx * dx + dy * dy) < kAreaRadius;
        o.inside[k] += o.in[k][a] ? 1 : 0;
      }
    }
    return o;
  }

  // Agents a and b of env e closer than the sum of their radii.
  static bool collide(const WorldState& state, size_t e, int a, int b) {
    const size_t m = static_cast<size_t>(state.num_envs);
    const double dx = state.agent_px[a * m + e] - state.agent_px[b * m + e];
    const double dy = state.agent_py[a * m + e] - state.agent_py[b * m + e];
    return std::sqrt(dx * dx + dy * dy) < 2 * kAgentSize;
  }

  static void individual_reward(const WorldState& state, int begin, int end, double* reward) {
    const size_t m = static_cast<size_t>(state.num_envs);
    for (size_t e = static_cast<size_t>(begin); e < static_cast<size_t>(end); ++e) {
      const Occupancy o = occupancy(state, e);
      for (int a = 0; a < kAgents; ++a) {
        double r = 0.0;
        for (int k = 0; k < kAreas; ++k) {
          if (o.in[k][a]) r += o.inside[k] >= 2 ? 1.0 : 0.1;
        }
        for (int b = 0; b < kAgents; ++b) {
          if (b != a && collide(state, e, a, b)) r -= 1.0;
        }
        reward[a * m + e] = r;
      }
    }
  }

  ScenarioLayout layout_;
  bool individual_;
};

}  // namespace

std::unique_ptr<Scenario> make_sparse_domain_scenario(const std::string& variant) {
  if (variant.empty() || variant == "team") return std::make_unique<SparseDomainScenario>(false);
  if (variant == "individual") return std::make_unique<SparseDomainScenario>(true);
  throw std::invalid_argument("field env.reward_variant = '" + variant +
                              "': unknown for sparse_domain (known: team, individual)");
}

}  // namespace cimarl::sim::particle
