#include "common/algorithm_info.h"

#include <iterator>
#include <stdexcept>

namespace cimarl {
namespace {

constexpr AlgorithmInfo kAlgorithms[] = {
    {"ddpg", AlgorithmFamily::kActorCritic, false},
    {"maddpg", AlgorithmFamily::kActorCritic, false},
    {"cimaddpg", AlgorithmFamily::kActorCritic, false},
    {"maac", AlgorithmFamily::kMaac, true},
    {"cimaac", AlgorithmFamily::kMaac, true},
};

}  // namespace

std::string known_algorithms() {
  std::string out;
  for (const AlgorithmInfo& a : kAlgorithms) out += (out.empty() ? "" : ", ") + std::string(a.name);
  return out;
}

const AlgorithmInfo& algorithm_info(const std::string& name) {
  for (const AlgorithmInfo& a : kAlgorithms) {
    if (name == a.name) return a;
  }
  throw std::invalid_argument("unknown algorithm '" + name + "' (known: " + known_algorithms() +
                              ")");
}

int batches_per_round(const config::ExperimentConfig& cfg, const TransitionLayout& layout) {
  return algorithm_info(cfg.algorithm()).family == AlgorithmFamily::kActorCritic ? layout.n_agents
                                                                                 : 1;
}

}  // namespace cimarl
