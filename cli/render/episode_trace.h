// Test episodes recorded for drawing: the greedy policy of the evaluation protocol
// (learner/evaluate.h) run on a scenario whose env describes itself (VectorEnv::scene),
// keeping each episode's first and last scene and every agent's path.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "nn/mlp.h"
#include "sim/env.h"
#include "sim/scene.h"

namespace cimarl::render {

struct EpisodeTrace {
  std::string scenario;
  std::string algorithm;
  int episode = 0;        // its number, 0-based
  sim::SceneFrame first;  // at the start
  sim::SceneFrame last;   // after the last step
  // [agent][step]: the agent's position at the start and after each step.
  std::vector<std::vector<sim::ScenePoint>> paths;
  std::vector<std::string> metric_names;  // the scenario's
  std::vector<double> metrics;            // at the last step, in the order of metric_names
  double episode_return = 0;              // sum over steps of the mean reward over agents
  int steps = 0;
};

// Runs `episodes` test episodes of cfg.scenario() with the actors in `policy_block`,
// exploration off (softmax of the logits; one-hot argmax for the categorical algorithms),
// as evaluate() acts. Episode k is the first episode of evaluation stream k of `seed`
// (kEvalStreamBase + k), so episodes 0..99 are those `cimarl eval` runs first with that
// seed. Throws std::invalid_argument when episodes < 1 or the scenario's env draws no
// scene. `make_env`: empty means sim::make_env.
std::vector<EpisodeTrace> record_episodes(const config::ExperimentConfig& cfg,
                                          const nn::Params& policy_block, int episodes,
                                          uint64_t seed, const sim::MakeEnvFn& make_env = {});

}  // namespace cimarl::render
