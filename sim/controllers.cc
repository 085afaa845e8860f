#include "sim/controllers.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/turtlebot3/nav_spec.h"

namespace cimarl::sim {
namespace {

namespace tb3 = turtlebot3;

// turtlebot3_nav "heading": turns towards the goal by the observed heading error (sin, cos),
// the harder the larger it is, and drives straight within 0.08 rad. It does not look at the
// lidar: it neither avoids walls nor the other robots.
void heading(const float* observations, int num_envs, float* actions) {
  const int n = tb3::kRobots * num_envs;
  std::fill(actions, actions + static_cast<size_t>(n) * tb3::kActionDim, 0.0f);
  for (int i = 0; i < n; ++i) {
    const float* o = observations + static_cast<size_t>(i) * tb3::kObsDim;
    const double error = std::atan2(o[tb3::kBeams + 1], o[tb3::kBeams + 2]);
    const int choice = error > 0.3     ? 4
                       : error > 0.08  ? 3
                       : error < -0.3  ? 0
                       : error < -0.08 ? 1
                                       : 2;
    actions[static_cast<size_t>(i) * tb3::kActionDim + choice] = 1.0f;
  }
}

}  // namespace

std::vector<std::string> controller_names(const EnvSpec& spec) {
  if (spec.scenario == tb3::kScenarioName) return {"heading"};
  return {};
}

ControllerFn make_controller(const std::string& name, const EnvSpec& spec) {
  if (spec.scenario == tb3::kScenarioName && name == "heading") return heading;
  std::string known;
  for (const std::string& c : controller_names(spec)) known += (known.empty() ? "" : ", ") + c;
  throw std::invalid_argument("controller '" + name + "': scenario '" + spec.scenario + "' has " +
                              (known.empty() ? "no controllers" : "only: " + known));
}

}  // namespace cimarl::sim
