#include "sim/particle/reference_replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/files.h"
#include "sim/particle/particle_env.h"
#include "sim/particle/scenarios/simple_spread.h"

namespace cimarl::sim::particle {

namespace {

constexpr int kAgents = SimpleSpreadScenario::kAgents;
constexpr int kLandmarks = SimpleSpreadScenario::kLandmarks;
constexpr int kObsDim = 18;

// Reads keys of one JSON object, prefixing errors with where the object is.
class Reader {
 public:
  Reader(const nlohmann::json& object, std::string where)
      : object_(object), where_(std::move(where)) {
    if (!object_.is_object()) fail("expected an object");
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(where_ + ": " + what);
  }

  const nlohmann::json& get(const std::string& key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) fail("missing key '" + key + "'");
    return *it;
  }

  double number(const std::string& key) const {
    const nlohmann::json& value = get(key);
    if (!value.is_number()) fail("key '" + key + "': expected a number");
    return value.get<double>();
  }

  std::vector<double> vector(const std::string& key, size_t length) const {
    const nlohmann::json& value = get(key);
    if (!value.is_array() || value.size() != length) {
      fail("key '" + key + "': expected an array of " + std::to_string(length) + " numbers" +
           (value.is_array() ? ", got " + std::to_string(value.size()) : ""));
    }
    std::vector<double> out;
    for (const nlohmann::json& x : value) {
      if (!x.is_number()) fail("key '" + key + "': expected numbers");
      out.push_back(x.get<double>());
    }
    return out;
  }

  // A rows x cols array of arrays, flattened row-major.
  std::vector<double> matrix(const std::string& key, size_t rows, size_t cols) const {
    const nlohmann::json& value = get(key);
    if (!value.is_array() || value.size() != rows) {
      fail("key '" + key + "': expected " + std::to_string(rows) + " rows" +
           (value.is_array() ? ", got " + std::to_string(value.size()) : ""));
    }
    std::vector<double> out;
    for (size_t r = 0; r < rows; ++r) {
      const nlohmann::json& row = value[r];
      if (!row.is_array() || row.size() != cols) {
        fail("key '" + key + "': row " + std::to_string(r) + ": expected " + std::to_string(cols) +
             " numbers" + (row.is_array() ? ", got " + std::to_string(row.size()) : ""));
      }
      for (const nlohmann::json& x : row) {
        if (!x.is_number()) {
          fail("key '" + key + "': row " + std::to_string(r) + ": expected numbers");
        }
        out.push_back(x.get<double>());
      }
    }
    return out;
  }

 private:
  const nlohmann::json& object_;
  std::string where_;
};

double max_abs_diff(const double* a, const double* b, size_t n) {
  double worst = 0.0;
  // NaN anywhere counts as an infinite error.
  for (size_t i = 0; i < n; ++i) {
    const double d = std::fabs(a[i] - b[i]);
    worst = std::isnan(d) ? INFINITY : std::max(worst, d);
  }
  return worst;
}

}  // namespace

double CaseReport::max_abs_error() const { return std::max({pos, vel, obs, reward, sum_min_dist}); }

std::vector<ReferenceCase> load_reference(const std::string& path) {
  const std::string text = read_file(path);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
  const Reader file(root, path);
  const nlohmann::json& cases = file.get("cases");
  if (!cases.is_array() || cases.empty()) file.fail("key 'cases': expected a non-empty array");
  std::vector<ReferenceCase> out;
  for (size_t c = 0; c < cases.size(); ++c) {
    const std::string where = path + ": case " + std::to_string(c);
    const Reader r(cases[c], where);
    ReferenceCase rc;
    if (const auto it = cases[c].find("kind"); it != cases[c].end() && it->is_string()) {
      rc.kind = it->get<std::string>();
    }
    rc.agent_pos = r.matrix("agent_pos", kAgents, 2);
    rc.agent_vel = r.matrix("agent_vel", kAgents, 2);
    rc.landmark_pos = r.matrix("landmark_pos", kLandmarks, 2);
    rc.initial_obs = r.matrix("initial_obs", kAgents, kObsDim);
    const nlohmann::json& steps = r.get("steps");
    if (!steps.is_array() || steps.empty()) r.fail("key 'steps': expected a non-empty array");
    for (size_t s = 0; s < steps.size(); ++s) {
      const Reader sr(steps[s], where + ": step " + std::to_string(s));
      ReferenceStep step;
      step.action = sr.matrix("action", kAgents, 5);
      step.agent_pos = sr.matrix("agent_pos", kAgents, 2);
      step.agent_vel = sr.matrix("agent_vel", kAgents, 2);
      step.obs = sr.matrix("obs", kAgents, kObsDim);
      step.reward = sr.vector("reward", kAgents);
      for (double x : sr.vector("collisions_incl_self", kAgents)) {
        step.collisions_incl_self.push_back(static_cast<int>(x));
      }
      step.sum_min_dist = sr.number("sum_min_dist");
      step.occupied_landmarks = static_cast<int>(sr.number("occupied_landmarks"));
      rc.steps.push_back(std::move(step));
    }
    out.push_back(std::move(rc));
  }
  return out;
}

std::vector<CaseReport> replay_reference(const std::vector<ReferenceCase>& cases) {
  SimpleSpreadOptions reference_rewards;
  reference_rewards.count_self_collisions = true;
  EnvOptions options;
  options.num_envs = 1;
  ParticleEnv env(make_simple_spread_scenario(reference_rewards), options);
  const size_t n_obs = static_cast<size_t>(kAgents) * kObsDim;
  std::vector<double> obs(n_obs), pos(2 * kAgents), vel(2 * kAgents), landmarks(2 * kLandmarks);
  std::vector<CaseReport> reports;
  for (const ReferenceCase& rc : cases) {
    CaseReport report;
    report.kind = rc.kind;
    env.set_state(0, rc.agent_pos.data(), rc.agent_vel.data(), rc.landmark_pos.data());
    std::copy(env.observations(), env.observations() + n_obs, obs.begin());
    report.obs = max_abs_diff(obs.data(), rc.initial_obs.data(), n_obs);
    for (const ReferenceStep& step : rc.steps) {
      env.step_f64(step.action.data());
      env.get_state(0, pos.data(), vel.data(), landmarks.data());
      std::copy(env.observations(), env.observations() + n_obs, obs.begin());
      report.pos =
          std::max(report.pos, max_abs_diff(pos.data(), step.agent_pos.data(), pos.size()));
      report.vel =
          std::max(report.vel, max_abs_diff(vel.data(), step.agent_vel.data(), vel.size()));
      report.obs = std::max(report.obs, max_abs_diff(obs.data(), step.obs.data(), n_obs));
      report.reward =
          std::max(report.reward, max_abs_diff(env.rewards_f64(), step.reward.data(), kAgents));
      double metrics[2];
      env.scenario().metrics(env.world(), 0, metrics);
      report.sum_min_dist =
          std::max(report.sum_min_dist, std::fabs(metrics[1] - step.sum_min_dist));
      bool counts_agree = static_cast<int>(metrics[0]) == step.occupied_landmarks;
      for (int a = 0; a < kAgents; ++a) {
        counts_agree &= agent_collisions(env.world(), 0, a, SimpleSpreadScenario::kAgentSize,
                                         true) == step.collisions_incl_self[static_cast<size_t>(a)];
      }
      report.count_mismatches += counts_agree ? 0 : 1;
      ++report.steps;
    }
    reports.push_back(report);
  }
  return reports;
}

}  // namespace cimarl::sim::particle
