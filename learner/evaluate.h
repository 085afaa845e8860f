// The evaluation protocol of SCENARIOS.md: exploration off (softmax of the logits), a
// fixed number of test episodes, coverage and distance at the last step of each.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "learner/nn/mlp.h"

namespace cimarl {

struct EvalResult {
  std::string scenario;
  std::string algorithm;
  int episodes = 0;
  double coverage_mean = 0, coverage_std = 0;
  double distance_mean = 0, distance_std = 0;
  double return_mean = 0;
};

// Runs `episodes` test episodes of cfg.scenario() with the actors in `policy_block` on
// random streams of `seed` that training never uses.
EvalResult evaluate(const config::ExperimentConfig& cfg, const nn::Params& policy_block,
                    int episodes, uint64_t seed);

// One JSON object with keys scenario, algorithm, episodes, coverage_mean, coverage_std,
// distance_mean, distance_std (and return_mean).
std::string to_json(const EvalResult& r);

}  // namespace cimarl
