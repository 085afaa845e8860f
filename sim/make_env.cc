// make_env, scenario_spec and scenario_names: the simulator-independent entry points of
// sim/env.h. Each simulator answers for its scenarios; the particle world for the rest.
#include "sim/env.h"

#include <algorithm>
#include <stdexcept>

#include "sim/particle/particle_env.h"
#include "sim/particle/scenario_registry.h"
#include "sim/turtlebot3/nav_env.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim {
namespace {

// A scenario of another simulator than the particle world: its spec without building it,
// and its batch. One entry each.
struct SimulatorScenario {
  const char* name;
  EnvSpec (*spec)(const EnvOptions& options);
  std::unique_ptr<VectorEnv> (*make)(const EnvOptions& options);
};

const std::vector<SimulatorScenario>& simulator_scenarios() {
  static const std::vector<SimulatorScenario> kScenarios = {
      // The TurtleBot3 world (DART): the spec checks the env options (fidelity, goals).
      {turtlebot3::kScenarioName,
       [](const EnvOptions& options) {
         turtlebot3::nav_options(options);
         return turtlebot3::nav_spec();
       },
       [](const EnvOptions& options) -> std::unique_ptr<VectorEnv> {
         return std::make_unique<turtlebot3::NavEnv>(options);
       }},
  };
  return kScenarios;
}

const SimulatorScenario* find_simulator_scenario(const std::string& name) {
  for (const SimulatorScenario& s : simulator_scenarios()) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

// The spec a ParticleEnv of this scenario reports (particle_env.cc fills it the same way).
// The particle scenario `name` (throws, listing every simulator's scenarios, otherwise).
std::unique_ptr<const particle::Scenario> particle_scenario(const std::string& name,
                                                            const std::string& variant) {
  const auto names = particle::particle_scenario_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : scenario_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown scenario '" + name + "' (known: " + known + ")");
  }
  return particle::make_scenario(name, variant);
}

EnvSpec particle_spec(const particle::ScenarioLayout& layout) {
  EnvSpec spec;
  spec.scenario = layout.name;
  spec.n_agents = layout.n_agents;
  spec.obs_dim = layout.obs_dim;
  spec.act_dim = particle::kActionDim;
  spec.episode_length = layout.episode_length;
  spec.metric_names = layout.metric_names;
  return spec;
}

}  // namespace

EnvOptions env_options(const config::ExperimentConfig& cfg) {
  EnvOptions options;
  options.scenario = cfg.scenario();
  options.num_envs = cfg.rollout().envs();
  options.seed = cfg.seed();
  options.threads = cfg.rollout().threads();
  options.reward_variant = cfg.env().reward_variant();
  options.fidelity = cfg.env().fidelity();
  options.goal_range = cfg.env().goal_range();
  options.goal_separation = cfg.env().goal_separation();
  return options;
}

std::unique_ptr<VectorEnv> make_env(const EnvOptions& options) {
  if (const SimulatorScenario* s = find_simulator_scenario(options.scenario)) {
    return s->make(options);
  }
  return std::make_unique<particle::ParticleEnv>(
      particle_scenario(options.scenario, options.reward_variant), options);
}

EnvSpec scenario_spec(const EnvOptions& options) {
  if (const SimulatorScenario* s = find_simulator_scenario(options.scenario)) {
    return s->spec(options);
  }
  // A particle scenario is its layout and rules only: cheap, no world state.
  return particle_spec(particle_scenario(options.scenario, options.reward_variant)->layout());
}

EnvSpec scenario_spec(const config::ExperimentConfig& cfg) {
  return scenario_spec(env_options(cfg));
}

std::vector<std::string> scenario_names() {
  std::vector<std::string> names = particle::particle_scenario_names();
  for (const SimulatorScenario& s : simulator_scenarios()) names.emplace_back(s.name);
  return names;
}

int metric_index(const EnvSpec& spec, const std::string& name, const std::string& field,
                 const std::string& origin) {
  const auto& names = spec.metric_names;
  if (name.empty()) return names.empty() ? -1 : 0;
  const auto it = std::find(names.begin(), names.end(), name);
  if (it != names.end()) return static_cast<int>(it - names.begin());
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(
      origin + ": field " + field + " = '" + name + "': scenario '" + spec.scenario +
      "' reports no such metric (it reports: " + (known.empty() ? "none" : known) + ")");
}

void check_env(const config::ExperimentConfig& cfg, const std::string& origin) {
  check_scenario(cfg.scenario(), origin);
  EnvSpec spec;
  try {
    spec = scenario_spec(cfg);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(origin + ": " + e.what());
  }
  metric_index(spec, cfg.train().progress_metric(), "train.progress_metric", origin);
}

void check_scenario(const std::string& name, const std::string& origin) {
  const auto names = scenario_names();
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(origin + ": field scenario = '" + name +
                              "': unknown scenario (known: " + known + ")");
}

std::vector<uint64_t> VectorEnv::rng_state() const {
  const size_t words = static_cast<size_t>(rng_words_per_env());
  std::vector<uint64_t> state(words * static_cast<size_t>(num_envs()));
  for (int e = 0; e < num_envs() && words > 0; ++e) get_env_rng(e, &state[words * e]);
  return state;
}

void VectorEnv::set_rng_state(const std::vector<uint64_t>& state) {
  const size_t words = static_cast<size_t>(rng_words_per_env());
  if (state.size() != words * static_cast<size_t>(num_envs())) {
    throw std::invalid_argument("set_rng_state (scenario '" + spec().scenario + "'): expected " +
                                std::to_string(words * num_envs()) + " words (" +
                                std::to_string(words) + " per env, " + std::to_string(num_envs()) +
                                " envs), got " + std::to_string(state.size()));
  }
  for (int e = 0; e < num_envs() && words > 0; ++e) set_env_rng(e, &state[words * e]);
}

}  // namespace cimarl::sim
