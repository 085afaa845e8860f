// make_algorithm: the one place that knows every algorithm class.
#include <memory>

#include "common/algorithm_info.h"
#include "learner/actor_critic.h"
#include "learner/algorithm.h"
#include "learner/maac.h"

namespace cimarl {

std::unique_ptr<Algorithm> make_algorithm(const config::ExperimentConfig& cfg,
                                          const TransitionLayout& layout) {
  switch (algorithm_info(cfg.algorithm()).family) {
    case AlgorithmFamily::kActorCritic:
      return std::make_unique<ActorCritic>(cfg, layout);
    case AlgorithmFamily::kMaac:
      return std::make_unique<Maac>(cfg, layout);
  }
  return nullptr;  // unreachable: algorithm_info throws for unknown names
}

}  // namespace cimarl
