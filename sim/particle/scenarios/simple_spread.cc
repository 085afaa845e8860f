#include "sim/particle/scenarios/simple_spread.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/particle/observation.h"

namespace cimarl::sim::particle {

namespace {
constexpr int kCommZeros = 4;  // the reference's silent communication channel
constexpr double kCollideBelow = 2 * SimpleSpreadScenario::kAgentSize;
}  // namespace

SimpleSpreadScenario::SimpleSpreadScenario(const SimpleSpreadOptions& options) : options_(options) {
  layout_.name = "simple_spread";
  layout_.n_agents = kAgents;
  layout_.n_landmarks = kLandmarks;
  layout_.agent_size = kAgentSize;
  layout_.landmark_size = 0.05;
  layout_.landmark_reach = kCoveredBelow;
  layout_.obs_dim = relative_observation_dim(kAgents, kLandmarks, kCommZeros);
  layout_.episode_length = 25;
  layout_.metric_names = {"coverage", "distance"};
}

void SimpleSpreadScenario::reset(WorldState& state, int env, Rng& rng) const {
  for (int a = 0; a < kAgents; ++a) {
    const size_t i = state.at(a, env);
    state.agent_px[i] = rng.uniform(-1.0, 1.0);
    state.agent_py[i] = rng.uniform(-1.0, 1.0);
    state.agent_vx[i] = 0.0;
    state.agent_vy[i] = 0.0;
  }
  for (int l = 0; l < kLandmarks; ++l) {
    const size_t i = state.at(l, env);
    state.landmark_px[i] = rng.uniform(-1.0, 1.0);
    state.landmark_py[i] = rng.uniform(-1.0, 1.0);
  }
}

void SimpleSpreadScenario::observe(const WorldState& state, int begin, int end, float* obs) const {
  write_relative_observations<kAgents, kLandmarks, kCommZeros>(state, begin, end, obs);
}

void SimpleSpreadScenario::spread_terms(const WorldState& state, size_t begin, size_t count,
                                        SpreadTerms& terms) {
  const size_t m = static_cast<size_t>(state.num_envs);
  const double* px = state.agent_px.data() + begin;
  const double* py = state.agent_py.data() + begin;
  const double* lx = state.landmark_px.data() + begin;
  const double* ly = state.landmark_py.data() + begin;
  // Loops over envs innermost, so each is a run of vector operations (sqrt included).
  for (int l = 0; l < kLandmarks; ++l) {
    double* nearest = terms.nearest[l];
    for (size_t e = 0; e < count; ++e) nearest[e] = INFINITY;
    for (int a = 0; a < kAgents; ++a) {
      for (size_t e = 0; e < count; ++e) {
        const double dx = px[a * m + e] - lx[l * m + e];
        const double dy = py[a * m + e] - ly[l * m + e];
        nearest[e] = std::min(nearest[e], std::sqrt(dx * dx + dy * dy));
      }
    }
  }
  int pair = 0;
  for (int a = 0; a < kAgents; ++a) {
    for (int b = a + 1; b < kAgents; ++b, ++pair) {
      double* hit = terms.pair_hit[pair];
      for (size_t e = 0; e < count; ++e) {
        const double dx = px[a * m + e] - px[b * m + e];
        const double dy = py[a * m + e] - py[b * m + e];
        hit[e] = std::sqrt(dx * dx + dy * dy) < kCollideBelow ? 1.0 : 0.0;
      }
    }
  }
}

void SimpleSpreadScenario::reward(const WorldState& state, int begin, int end,
                                  double* reward) const {
  const size_t m = static_cast<size_t>(state.num_envs);
  const double self_collisions = options_.count_self_collisions ? 1.0 : 0.0;
  SpreadTerms terms;
  for (size_t first = static_cast<size_t>(begin); first < static_cast<size_t>(end);
       first += SpreadTerms::kChunk) {
    const size_t count = std::min<size_t>(SpreadTerms::kChunk, static_cast<size_t>(end) - first);
    spread_terms(state, first, count, terms);
    for (size_t e = 0; e < count; ++e) {
      // -sum over landmarks of the nearest agent's distance, accumulated as the reference does.
      const double landmark_term = -terms.nearest[0][e] - terms.nearest[1][e] - terms.nearest[2][e];
      // Pairs (0,1), (0,2), (1,2): each agent's count of the others it collides with.
      const double collisions0 = terms.pair_hit[0][e] + terms.pair_hit[1][e];
      const double collisions1 = terms.pair_hit[0][e] + terms.pair_hit[2][e];
      const double collisions2 = terms.pair_hit[1][e] + terms.pair_hit[2][e];
      const double shared = (landmark_term - self_collisions - collisions0) +
                            (landmark_term - self_collisions - collisions1) +
                            (landmark_term - self_collisions - collisions2);
      for (int a = 0; a < kAgents; ++a) reward[a * m + first + e] = shared;
    }
  }
}

void SimpleSpreadScenario::metrics(const WorldState& state, int env, double* out) const {
  double covered = 0.0;
  double distance = 0.0;
  for (int l = 0; l < kLandmarks; ++l) {
    double nearest = INFINITY;
    for (int a = 0; a < kAgents; ++a) {
      const double dx = state.agent_px[state.at(a, env)] - state.landmark_px[state.at(l, env)];
      const double dy = state.agent_py[state.at(a, env)] - state.landmark_py[state.at(l, env)];
      nearest = std::min(nearest, std::sqrt(dx * dx + dy * dy));
    }
    distance += nearest;
    covered += nearest < kCoveredBelow ? 1.0 : 0.0;
  }
  out[0] = covered;
  out[1] = distance;
}

int agent_collisions(const WorldState& state, int env, int agent, double agent_size,
                     bool include_self) {
  int count = 0;
  for (int j = 0; j < state.n_agents; ++j) {
    if (j == agent && !include_self) continue;
    const double dx = state.agent_px[state.at(agent, env)] - state.agent_px[state.at(j, env)];
    const double dy = state.agent_py[state.at(agent, env)] - state.agent_py[state.at(j, env)];
    if (std::sqrt(dx * dx + dy * dy) < agent_size + agent_size) ++count;
  }
  return count;
}

std::unique_ptr<Scenario> make_simple_spread_scenario(const SimpleSpreadOptions& options) {
  return std::make_unique<SimpleSpreadScenario>(options);
}

std::unique_ptr<Scenario> make_simple_spread_scenario(const std::string& variant) {
  if (!variant.empty()) {
    throw std::invalid_argument("field env.reward_variant = '" + variant +
                                "': simple_spread has only its dense reward (leave it empty)");
  }
  return make_simple_spread_scenario(SimpleSpreadOptions{});
}

}  // namespace cimarl::sim::particle
