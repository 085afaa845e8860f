// The particle scenarios make_env knows, by name.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sim/particle/scenario.h"

namespace cimarl::sim::particle {

std::vector<std::string> particle_scenario_names();

// The scenario `name` with reward variant `variant` (empty: the scenario's first, `team`
// for the sparse tasks); throws std::invalid_argument naming the unknown name or variant
// and the known ones.
std::unique_ptr<Scenario> make_scenario(const std::string& name, const std::string& variant = "");

}  // namespace cimarl::sim::particle
