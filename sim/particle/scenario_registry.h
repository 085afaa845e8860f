// The particle scenarios make_env knows, by name.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sim/particle/scenario.h"

namespace cimarl::sim::particle {

std::vector<std::string> particle_scenario_names();

// The scenario `name`; throws std::invalid_argument naming it and the known ones.
std::unique_ptr<Scenario> make_scenario(const std::string& name);

}  // namespace cimarl::sim::particle
