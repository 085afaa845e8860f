// sim::scenario_spec: the shapes, length bound and metric names of a scenario without
// building its world, equal to what the built batch reports.
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "sim/env.h"

namespace cimarl::sim {
namespace {

TEST(ScenarioSpec, EqualsTheSpecOfTheBuiltBatch) {
  for (const std::string& name : scenario_names()) {
    for (const std::string variant : {"", "team", "individual"}) {
      SCOPED_TRACE(name + " " + variant);
      EnvOptions options;
      options.scenario = name;
      options.reward_variant = variant;
      options.num_envs = 3;
      std::unique_ptr<VectorEnv> env;
      try {
        env = make_env(options);
      } catch (const std::invalid_argument&) {
        EXPECT_THROW(scenario_spec(options), std::invalid_argument);  // variant unknown here
        continue;
      }
      const EnvSpec spec = scenario_spec(options);
      const EnvSpec& built = env->spec();
      EXPECT_EQ(spec.scenario, built.scenario);
      EXPECT_EQ(spec.n_agents, built.n_agents);
      EXPECT_EQ(spec.obs_dim, built.obs_dim);
      EXPECT_EQ(spec.act_dim, built.act_dim);
      EXPECT_EQ(spec.episode_length, built.episode_length);
      EXPECT_EQ(spec.metric_names, built.metric_names);
    }
  }
}

TEST(ScenarioSpec, FromConfigAndUnknownScenario) {
  config::ExperimentConfig cfg;
  cfg.set_scenario("sparse_domain");
  const EnvSpec spec = scenario_spec(cfg);
  EXPECT_EQ(spec.n_agents, 4);
  EXPECT_EQ(spec.episode_length, 45);
  EXPECT_EQ(spec.metric_names, (std::vector<std::string>{"coverage", "distance"}));
  cfg.set_scenario("nope");
  EXPECT_THROW(scenario_spec(cfg), std::invalid_argument);
}

TEST(ScenarioSpec, MetricIndexByName) {
  EnvOptions options;
  options.scenario = "simple_spread";
  const EnvSpec spec = scenario_spec(options);
  EXPECT_EQ(metric_index(spec, "", "train.progress_metric", "cfg"), 0);
  EXPECT_EQ(metric_index(spec, "distance", "train.progress_metric", "cfg"), 1);
  try {
    metric_index(spec, "steps_to_goal", "train.progress_metric", "cfg");
    FAIL() << "unknown metric accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "cfg: field train.progress_metric = 'steps_to_goal': scenario 'simple_spread' "
                 "reports no such metric (it reports: coverage, distance)");
  }
}

}  // namespace
}  // namespace cimarl::sim
