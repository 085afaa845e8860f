// make_env and scenario_names: the simulator-independent entry points of sim/env.h.
#include "sim/env.h"

#include <algorithm>
#include <stdexcept>

#include "sim/particle/particle_env.h"
#include "sim/particle/scenario_registry.h"
#include "sim/turtlebot3/nav_env.h"
#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim {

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
  if (options.scenario == turtlebot3::kScenarioName) {
    return std::make_unique<turtlebot3::NavEnv>(options);
  }
  const auto particle_names = particle::particle_scenario_names();
  if (std::find(particle_names.begin(), particle_names.end(), options.scenario) ==
      particle_names.end()) {
    std::string known;
    for (const auto& n : scenario_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown scenario '" + options.scenario + "' (known: " + known +
                                ")");
  }
  return std::make_unique<particle::ParticleEnv>(
      particle::make_scenario(options.scenario, options.reward_variant), options);
}

std::vector<std::string> scenario_names() {
  std::vector<std::string> names = particle::particle_scenario_names();
  names.emplace_back(turtlebot3::kScenarioName);
  return names;
}

void check_env(const config::ExperimentConfig& cfg, const std::string& origin) {
  check_scenario(cfg.scenario(), origin);
  try {
    if (cfg.scenario() == turtlebot3::kScenarioName) {
      turtlebot3::nav_options(env_options(cfg));
      return;
    }
    particle::make_scenario(cfg.scenario(), cfg.env().reward_variant());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(origin + ": " + e.what());
  }
}

void check_scenario(const std::string& name, const std::string& origin) {
  const auto names = scenario_names();
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  std::string known;
  for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument(origin + ": field scenario = '" + name +
                              "': unknown scenario (known: " + known + ")");
}

}  // namespace cimarl::sim
