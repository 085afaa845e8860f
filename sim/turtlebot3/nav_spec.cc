#include "sim/turtlebot3/nav_spec.h"

#include <sstream>
#include <stdexcept>

#include "sim/turtlebot3/goals.h"

namespace cimarl::sim::turtlebot3 {

namespace {

std::string field_error(const std::string& field, double value, const std::string& why) {
  std::ostringstream out;
  out << "field env." << field << " = '" << value << "': " << why;
  return out.str();
}

}  // namespace

std::string fidelity_names() { return "planar, dynamic"; }

NavOptions nav_options(const EnvOptions& options) {
  NavOptions nav;
  if (options.fidelity == "planar" || options.fidelity.empty()) {
    nav.fidelity = Fidelity::kPlanar;
  } else if (options.fidelity == "dynamic") {
    nav.fidelity = Fidelity::kDynamic;
  } else {
    throw std::invalid_argument("field env.fidelity = '" + options.fidelity +
                                "': unknown fidelity for " + kScenarioName +
                                " (known: " + fidelity_names() + ")");
  }
  if (!options.reward_variant.empty()) {
    throw std::invalid_argument("field env.reward_variant = '" + options.reward_variant +
                                "': " + kScenarioName + " has one reward (leave the field empty)");
  }
  const NavParams params;
  nav.goal_range = options.goal_range;
  nav.goal_separation = options.goal_separation;
  const double max_range = params.arena_half - params.body_radius;
  if (!(nav.goal_range > 0.0 && nav.goal_range <= max_range)) {
    throw std::invalid_argument(
        field_error("goal_range", nav.goal_range,
                    "must be in (0, " + std::to_string(max_range) + "] (goals inside the walls)"));
  }
  if (!(nav.goal_separation >= 0.0)) {
    throw std::invalid_argument(
        field_error("goal_separation", nav.goal_separation, "must be >= 0"));
  }
  // Placement must succeed with the per-episode budget: probe a fixed stream.
  Rng probe(0x7B3A11CEull);
  double goals[kRobots][2];
  for (int episode = 0; episode < 64; ++episode) {
    if (!sample_goals(params, nav, probe, 10, goals)) {
      std::ostringstream out;
      out << "field env.goal_separation = '" << nav.goal_separation << "' with env.goal_range = '"
          << nav.goal_range << "': cannot place " << kRobots << " goals in [-" << nav.goal_range
          << ", " << nav.goal_range << "]^2 at least " << nav.goal_separation
          << " m from the starts and each other";
      throw std::invalid_argument(out.str());
    }
  }
  return nav;
}

EnvSpec nav_spec() {
  EnvSpec spec;
  spec.scenario = kScenarioName;
  spec.n_agents = kRobots;
  spec.obs_dim = kObsDim;
  spec.act_dim = kActionDim;
  spec.episode_length = kEpisodeLength;
  spec.metric_names = {"success_rate", "collision_rate", "steps_to_goal"};
  return spec;
}

}  // namespace cimarl::sim::turtlebot3
