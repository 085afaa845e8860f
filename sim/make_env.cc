// make_env and scenario_names: the simulator-independent entry points of sim/env.h.
#include "sim/env.h"
#include "sim/particle/particle_env.h"
#include "sim/particle/scenario_registry.h"

namespace cimarl::sim {

std::unique_ptr<VectorEnv> make_env(const EnvOptions& options) {
  return std::make_unique<particle::ParticleEnv>(particle::make_scenario(options.scenario),
                                                 options);
}

std::vector<std::string> scenario_names() { return particle::particle_scenario_names(); }

}  // namespace cimarl::sim
