#include "ros2/policy.h"

#include <algorithm>
#include <stdexcept>

#include "common/config.h"
#include "common/transition.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"
#include "sim/env.h"

namespace cimarl::ros2 {

TurtleBot3Policy::TurtleBot3Policy(const std::string& checkpoint_or_run) : rng_(Rng(1)) {
  const proto::Checkpoint ckpt = read_checkpoint_or_run(checkpoint_or_run, &path_);
  cfg_ = parse_config_text(ckpt.config_text(), path_ + " (embedded config)");
  if (cfg_.scenario() != tb3::kScenarioName) {
    throw std::invalid_argument(path_ + ": scenario '" + cfg_.scenario() + "' is not " +
                                tb3::kScenarioName +
                                ": only a TurtleBot3 navigation policy can drive the robots");
  }
  episodes_ = ckpt.episodes();
  const sim::EnvSpec spec = sim::scenario_spec(cfg_);
  if (spec.n_agents != tb3::kRobots || spec.obs_dim != tb3::kObsDim ||
      spec.act_dim != tb3::kActionDim) {
    throw std::invalid_argument(path_ + ": the checkpoint's shapes are not turtlebot3_nav's");
  }
  auto algorithm =
      make_algorithm(cfg_, TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim});
  algorithm->load(ckpt.learner());
  PolicyShape shape{spec.n_agents, spec.obs_dim, spec.act_dim, cfg_.network().hidden(),
                    cfg_.network().layers()};
  shape.action_mode = action_mode_for(cfg_.algorithm());
  policy_ = PolicySet(shape, 1);
  const nn::Params& block = algorithm->policy().block();
  if (block.size() != policy_.block().size()) {
    throw std::invalid_argument(path_ + ": policy block of " + std::to_string(block.size()) +
                                " floats, the scenario's actors have " +
                                std::to_string(policy_.block().size()));
  }
  std::copy(block.begin(), block.end(), policy_.block().begin());
}

void TurtleBot3Policy::act(const float obs[tb3::kRobots * tb3::kObsDim],
                           int command[tb3::kRobots]) {
  // [agent][batch = 1][obs]: the robots' observations in order.
  policy_.act(obs, 1, /*explore=*/false, cfg_.train().gumbel_temperature(), rng_, actions_.data());
  for (int r = 0; r < tb3::kRobots; ++r) {
    const float* a = actions_.data() + r * tb3::kActionDim;
    command[r] = static_cast<int>(std::max_element(a, a + tb3::kActionDim) - a);
  }
}

void command_velocity(const tb3::NavParams& params, int command, double* v, double* w) {
  *v = std::min(params.command_linear, params.max_linear);
  *w = std::clamp(params.command_angular[static_cast<size_t>(command)], -params.max_angular,
                  params.max_angular);
}

}  // namespace cimarl::ros2
