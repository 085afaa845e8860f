// evaluate(): the kept episodes are the first to start, not the first to end, and the
// results (and their JSON) carry the scenario's metrics by name.
#include "learner/evaluate.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "learner/algorithm.h"
#include "tests/support/varied_length_env.h"

namespace cimarl {
namespace {

using testing::VariedLengthEnv;

config::ExperimentConfig varied_config() {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario(VariedLengthEnv::test_spec().scenario);
  cfg.mutable_network()->set_hidden(16);
  cfg.mutable_network()->set_layers(1);
  return cfg;
}

nn::Params untrained_policy(const config::ExperimentConfig& cfg, const sim::EnvSpec& spec) {
  return make_algorithm(cfg, TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim})
      ->policy()
      .block();
}

struct Episode {
  int start, env, length;
  double mark;
};

double mean_of(const std::vector<Episode>& v, double (*f)(const Episode&)) {
  double s = 0;
  for (const Episode& e : v) s += f(e);
  return s / v.size();
}

TEST(Evaluate, KeepsTheFirstEpisodesToStartAndNamesTheMetrics) {
  const auto cfg = varied_config();
  const int kEpisodes = 150;  // more than the 100 envs evaluate runs
  const uint64_t kSeed = 9;
  const EvalResult r = evaluate(cfg, untrained_policy(cfg, VariedLengthEnv::test_spec()), kEpisodes,
                                kSeed, testing::varied_length_envs());

  // What evaluate should keep, from the envs' own streams: evaluate's envs are
  // Rng::derive(seed, 2^48 + e) for e < 100; each env's episodes follow one another, after
  // the one its constructor drew (the worker's reset_all() replaces it).
  sim::EnvOptions eo;
  eo.num_envs = 100;
  eo.seed = kSeed;
  eo.stream_base = 1ull << 48;
  std::vector<Episode> all;
  for (int e = 0; e < eo.num_envs; ++e) {
    int start = 0;
    const auto draws = VariedLengthEnv::draws(eo, e, 9);
    for (auto it = draws.begin() + 1; it != draws.end(); ++it) {
      const auto [length, mark] = *it;
      all.push_back({start, e, length, mark});
      start += length;
    }
  }
  std::vector<Episode> first_started = all, first_ended = all;
  std::sort(first_started.begin(), first_started.end(), [](const Episode& a, const Episode& b) {
    return std::tie(a.start, a.env) < std::tie(b.start, b.env);
  });
  std::sort(first_ended.begin(), first_ended.end(), [](const Episode& a, const Episode& b) {
    return std::make_tuple(a.start + a.length, a.env) < std::make_tuple(b.start + b.length, b.env);
  });
  first_started.resize(kEpisodes);
  first_ended.resize(kEpisodes);
  auto length = [](const Episode& e) { return static_cast<double>(e.length); };
  auto mark = [](const Episode& e) { return e.mark; };
  auto success = [](const Episode& e) {
    return e.length < VariedLengthEnv::kMaxLength ? 1.0 : 0.0;
  };
  // The test tells the two apart: the first to end are the short ones.
  ASSERT_LT(mean_of(first_ended, length), mean_of(first_started, length) - 0.5);

  EXPECT_EQ(r.episodes, kEpisodes);
  ASSERT_EQ(r.metrics.size(), 3u);
  EXPECT_EQ(r.metrics[0].name, "success_rate");
  EXPECT_EQ(r.metrics[1].name, "collision_rate");
  EXPECT_EQ(r.metrics[2].name, "steps_to_goal");
  ASSERT_NE(r.metric("steps_to_goal"), nullptr);
  EXPECT_NEAR(r.metric("steps_to_goal")->mean, mean_of(first_started, length), 1e-12);
  EXPECT_NEAR(r.metric("collision_rate")->mean, mean_of(first_started, mark), 1e-12);
  EXPECT_NEAR(r.metric("success_rate")->mean, mean_of(first_started, success), 1e-12);
  double var = 0;
  const double m = mean_of(first_started, length);
  for (const Episode& e : first_started) var += (e.length - m) * (e.length - m);
  EXPECT_NEAR(r.metric("steps_to_goal")->std, std::sqrt(var / kEpisodes), 1e-12);
  EXPECT_EQ(r.metric("coverage"), nullptr);
  EXPECT_EQ(r.coverage_mean, 0.0);

  const std::string json = to_json(r);
  for (const char* key :
       {"\"scenario\": \"test_varied_length\"", "\"episodes\": 150", "\"success_rate_mean\": ",
        "\"success_rate_std\": ", "\"collision_rate_mean\": ", "\"collision_rate_std\": ",
        "\"steps_to_goal_mean\": ", "\"steps_to_goal_std\": ", "\"return_mean\": "}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << " in " << json;
  }
  EXPECT_EQ(json.find("coverage"), std::string::npos) << json;
}

TEST(Evaluate, ParticleJsonKeepsItsKeysInOrder) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm("maddpg");
  cfg.set_scenario("simple_spread");
  const sim::EnvSpec spec = sim::scenario_spec(cfg);
  const EvalResult r = evaluate(cfg, untrained_policy(cfg, spec), 10, 3);
  EXPECT_EQ(r.coverage_mean, r.metric("coverage")->mean);
  EXPECT_EQ(r.distance_std, r.metric("distance")->std);
  const std::string json = to_json(r);
  size_t at = 0;
  for (const char* key :
       {"\"scenario\"", "\"algorithm\"", "\"episodes\"", "\"coverage_mean\"", "\"coverage_std\"",
        "\"distance_mean\"", "\"distance_std\"", "\"return_mean\""}) {
    const size_t found = json.find(key);
    ASSERT_NE(found, std::string::npos) << key << " in " << json;
    EXPECT_GE(found, at) << key << " out of order in " << json;
    at = found;
  }
  EXPECT_EQ(describe_metrics(r).rfind("coverage ", 0), 0u) << describe_metrics(r);
}

// JSON has no inf or nan: such a value is null and named in "non_finite", so the line stays
// valid JSON for every reader (report, experiment).
TEST(Evaluate, JsonWritesNonFiniteValuesAsNullAndSaysWhich) {
  EvalResult r;
  r.scenario = "simple_spread";
  r.algorithm = "maddpg";
  r.episodes = 3;
  r.metrics = {{"coverage", 0.5, std::nan("")}, {"distance", HUGE_VAL, 0.25}};
  r.return_mean = -HUGE_VAL;
  const std::string json = to_json(r);
  for (const char* bad : {": inf", ": -inf", ": nan", ": -nan"}) {
    EXPECT_EQ(json.find(bad), std::string::npos) << json;
  }
  const nlohmann::json j = nlohmann::json::parse(json);  // throws on invalid JSON
  EXPECT_EQ(j["coverage_mean"].get<double>(), 0.5);
  EXPECT_TRUE(j["coverage_std"].is_null());
  EXPECT_TRUE(j["distance_mean"].is_null());
  EXPECT_EQ(j["distance_std"].get<double>(), 0.25);
  EXPECT_TRUE(j["return_mean"].is_null());
  EXPECT_EQ(j["non_finite"],
            nlohmann::json::array({"coverage_std", "distance_mean", "return_mean"}));
  EXPECT_NE(j["note"].get<std::string>().find("inf or nan"), std::string::npos);

  r.metrics = {{"coverage", 0.5, 0.1}};
  r.return_mean = 1;
  EXPECT_FALSE(nlohmann::json::parse(to_json(r)).contains("non_finite"));
}

}  // namespace
}  // namespace cimarl
