// The algorithms by name, and what other roles need to know of one without its code: how
// many batches a round takes (the replay service's rate limiter) and how its actors act.
// One table (algorithm_info.cc) that make_algorithm (algorithm_factory.cc) also builds
// from, so a name known to one is known to all. Links nothing but the config.
#pragma once

#include <string>

#include "common/proto/config.pb.h"
#include "common/transition.h"

namespace cimarl {

enum class AlgorithmFamily {
  kActorCritic,  // ddpg, maddpg, cimaddpg (learner/actor_critic.h): one batch per agent
  kMaac,         // maac, cimaac (learner/maac.h): one batch for all agents
};

struct AlgorithmInfo {
  const char* name;
  AlgorithmFamily family;
  bool categorical_actions;  // one-hot categorical (MAAC), else Gumbel-softmax relaxed
};

// The entry of `name`; throws std::invalid_argument listing the known names otherwise.
const AlgorithmInfo& algorithm_info(const std::string& name);

// "ddpg, maddpg, cimaddpg, maac, cimaac"
std::string known_algorithms();

// What make_algorithm(cfg, layout)->batches_per_round() returns, without building the
// networks (the replay service sizes its rate limiter with it).
int batches_per_round(const config::ExperimentConfig& cfg, const TransitionLayout& layout);

}  // namespace cimarl
