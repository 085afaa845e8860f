// The evaluation protocol of docs/spec/tasks.md: exploration off (softmax of the logits), a
// fixed number of test episodes, the scenario's metrics at the last step of each.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/proto/config.pb.h"
#include "common/random_streams.h"
#include "nn/mlp.h"
#include "sim/controllers.h"
#include "sim/env.h"

namespace cimarl {

// Env k of an evaluation draws its episodes from stream kEvalStreamBase + k of the seed, far
// from every training stream (common/random_streams.h).
inline constexpr uint64_t kEvalStreamBase = streams::kEvalBase;

struct MetricStat {
  std::string name;  // one of the scenario's metric names
  double mean = 0, std = 0;
};

struct EvalResult {
  std::string scenario;
  std::string algorithm;
  int episodes = 0;
  std::vector<MetricStat> metrics;  // the scenario's, in the order of its metric names
  double return_mean = 0;
  // Copies of metrics "coverage" and "distance" when the scenario has them (the particle
  // tasks), 0 otherwise; kept for the callers written before metrics had names.
  double coverage_mean = 0, coverage_std = 0;
  double distance_mean = 0, distance_std = 0;

  // The metric called `name`, or nullptr.
  const MetricStat* metric(const std::string& name) const;
};

// Runs `episodes` test episodes of cfg.scenario() with the actors in `policy_block` on
// random streams of `seed` that training never uses. The episodes are the first
// `episodes` to start (by step, then env index), not the first to end, so that short
// episodes are not favoured where episodes end at different steps. `make_env`: empty
// means sim::make_env.
// With `controller` set, it acts instead of the policy (policy_block is then not read) on the
// same episodes; the result's algorithm is "controller:<controller_name>".
EvalResult evaluate(const config::ExperimentConfig& cfg, const nn::Params& policy_block,
                    int episodes, uint64_t seed, const sim::MakeEnvFn& make_env = {},
                    const sim::ControllerFn& controller = {},
                    const std::string& controller_name = "");

// One JSON object with keys scenario, algorithm, episodes, then M_mean and M_std for each
// metric M of the scenario (coverage_mean, coverage_std, distance_mean, distance_std for
// the particle tasks; success_rate_mean ... steps_to_goal_std for turtlebot3_nav), then, for
// turtlebot3_nav, success_rate and collision_rate (the means again, by docs/spec/tasks.md's
// names), then return_mean. A value that is inf or nan is written null (JSON has neither)
// and its key listed in "non_finite", with a "note" saying why.
std::string to_json(const EvalResult& r);

// "coverage 0.512 +- 0.100, distance 1.234 +- 0.456, return -12.345": the metrics and the
// mean return as the eval commands print them.
std::string describe_metrics(const EvalResult& r);

}  // namespace cimarl
