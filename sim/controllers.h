// Hand-written controllers: fixed rules that act on the observations a policy sees, the
// reference a learner is judged against on the same test episodes (`cimarl eval --controller`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sim/env.h"

namespace cimarl::sim {

// Writes one action vector per agent and env ([agent][env][act_dim]) for the observations
// ([agent][env][obs_dim]) of `num_envs` envs.
using ControllerFn = std::function<void(const float* observations, int num_envs, float* actions)>;

// The controllers a scenario has, by name ({"heading"} for turtlebot3_nav, none elsewhere).
std::vector<std::string> controller_names(const EnvSpec& spec);

// The controller `name` for `spec`'s scenario; throws std::invalid_argument naming the
// scenario and the controllers it has otherwise.
ControllerFn make_controller(const std::string& name, const EnvSpec& spec);

}  // namespace cimarl::sim
