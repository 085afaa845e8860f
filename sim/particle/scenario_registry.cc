#include "sim/particle/scenario_registry.h"

#include <stdexcept>

namespace cimarl::sim::particle {

// One line per scenario; scenarios/<name>.cc defines make_<name>_scenario(variant), which
// throws std::invalid_argument naming env.reward_variant for a variant it does not know.
#define CIMARL_PARTICLE_SCENARIOS(X) \
  X(simple_spread)                   \
  X(sparse_spread)                   \
  X(sparse_domain)

#define CIMARL_DECLARE_SCENARIO(name) \
  std::unique_ptr<Scenario> make_##name##_scenario(const std::string& variant);
CIMARL_PARTICLE_SCENARIOS(CIMARL_DECLARE_SCENARIO)
#undef CIMARL_DECLARE_SCENARIO

namespace {

struct ScenarioEntry {
  const char* name;
  std::unique_ptr<Scenario> (*make)(const std::string& variant);
};

#define CIMARL_SCENARIO_ENTRY(name) ScenarioEntry{#name, &make_##name##_scenario},
constexpr ScenarioEntry kScenarios[] = {CIMARL_PARTICLE_SCENARIOS(CIMARL_SCENARIO_ENTRY)};
#undef CIMARL_SCENARIO_ENTRY

}  // namespace

std::vector<std::string> particle_scenario_names() {
  std::vector<std::string> names;
  for (const ScenarioEntry& entry : kScenarios) names.emplace_back(entry.name);
  return names;
}

std::unique_ptr<Scenario> make_scenario(const std::string& name, const std::string& variant) {
  std::string known;
  for (const ScenarioEntry& entry : kScenarios) {
    if (name == entry.name) return entry.make(variant);
    known += known.empty() ? entry.name : std::string(", ") + entry.name;
  }
  throw std::invalid_argument("unknown scenario '" + name + "' (known: " + known + ")");
}

}  // namespace cimarl::sim::particle
