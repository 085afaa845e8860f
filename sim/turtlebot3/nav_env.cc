#include "sim/turtlebot3/nav_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/turtlebot3/goals.h"
#include "sim/turtlebot3/observation.h"

namespace cimarl::sim::turtlebot3 {

namespace {

const EnvOptions& checked(const EnvOptions& options) {
  check_batch_options(options);
  return options;
}

// Restarts of the goal set per episode; options were probed with far fewer.
constexpr int kGoalRestarts = 1000;
constexpr double kTwoPi = 6.283185307179586;

}  // namespace

struct NavEnv::Arena {
  Arena(const NavParams& params, Fidelity fidelity, Rng stream)
      : world(params, fidelity), rng(stream) {}
  NavWorld world;
  Rng rng;
  double goals[kRobots][2] = {};
  std::array<Outcome, kRobots> outcome{};
  std::array<int32_t, kRobots> reached_step{};
  std::array<double, kRobots> last_v{}, last_w{};
};

NavEnv::NavEnv(const EnvOptions& options)
    : nav_(nav_options(checked(options))),
      spec_(nav_spec()),
      pool_(std::min(options.threads, options.num_envs)) {
  const size_t m = static_cast<size_t>(options.num_envs);
  envs_.reserve(m);
  for (size_t e = 0; e < m; ++e) {
    envs_.push_back(std::make_unique<Arena>(params_, nav_.fidelity,
                                            Rng::derive(options.seed, options.stream_base + e)));
  }
  observations_.assign(kRobots * m * kObsDim, 0.0f);
  rewards_.assign(kRobots * m, 0.0f);
  terminal_.assign(m, 0);
  episode_done_.assign(m, 0);
  agent_done_.assign(kRobots * m, 0);
  metrics_.assign(m * spec_.metric_names.size(), 0.0);
  episode_step_.assign(m, 0);
  slice_begin_ = pool_.slice_bounds(options.num_envs);
  reset_all();
}

NavEnv::~NavEnv() = default;

void NavEnv::reset_env(int env) {
  Arena& a = *envs_[static_cast<size_t>(env)];
  if (!sample_goals(params_, nav_, a.rng, kGoalRestarts, a.goals)) {
    // Unreachable after nav_options' probe unless the stream is extraordinarily unlucky.
    throw std::runtime_error(
        "turtlebot3_nav: could not place goals (env.goal_range, "
        "env.goal_separation)");
  }
  set_state(env, params_.starts.data(), a.goals);
}

void NavEnv::set_state(int env, const Pose2 poses[kRobots], const double goals[kRobots][2]) {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("NavEnv::set_state: env " + std::to_string(env) + " not in [0, " +
                            std::to_string(num_envs()) + ")");
  }
  const size_t i = static_cast<size_t>(env);
  Arena& a = *envs_[i];
  a.world.set_poses(poses);
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    a.goals[r][0] = goals[r][0];
    a.goals[r][1] = goals[r][1];
    a.outcome[k] = Outcome::kMoving;
    a.reached_step[k] = kEpisodeLength;
    a.last_v[k] = 0.0;
    a.last_w[k] = 0.0;
    agent_done_[k * envs_.size() + i] = 0;
  }
  observe(env);
  episode_step_[i] = 0;
  episode_done_[i] = 0;
  terminal_[i] = 0;
}

void NavEnv::reset_all() {
  for (int e = 0; e < num_envs(); ++e) reset_env(e);
}

void NavEnv::reset_done() {
  for (int e = 0; e < num_envs(); ++e) {
    if (episode_done_[static_cast<size_t>(e)]) reset_env(e);
  }
}

void NavEnv::step(const float* actions) {
  pool_.run(pool_.threads(), [this, actions](int slice) {
    for (int e = slice_begin_[static_cast<size_t>(slice)];
         e < slice_begin_[static_cast<size_t>(slice) + 1]; ++e) {
      step_env(e, actions);
    }
  });
}

void NavEnv::step_env(int env, const float* actions) {
  const size_t i = static_cast<size_t>(env);
  const size_t m = envs_.size();
  Arena& a = *envs_[i];
  if (episode_done_[i]) {  // stays finished until reset_done()
    for (size_t k = 0; k < kRobots; ++k) rewards_[k * m + i] = 0.0f;
    return;
  }
  double v[kRobots], w[kRobots];
  uint8_t held[kRobots];
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    held[r] = a.outcome[k] != Outcome::kMoving ? 1 : 0;
    const float* act = actions + (k * m + i) * kActionDim;
    const int best = static_cast<int>(std::max_element(act, act + kActionDim) - act);
    v[r] = held[r] ? 0.0 : std::min(params_.command_linear, params_.max_linear);
    w[r] = held[r] ? 0.0
                   : std::clamp(params_.command_angular[static_cast<size_t>(best)],
                                -params_.max_angular, params_.max_angular);
  }
  advance_env(env, v, w, held);
}

void NavEnv::step_commands(int env, const double v_in[kRobots], const double w_in[kRobots]) {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("NavEnv::step_commands: env " + std::to_string(env) + " not in [0, " +
                            std::to_string(num_envs()) + ")");
  }
  const size_t i = static_cast<size_t>(env);
  const size_t m = envs_.size();
  if (episode_done_[i]) {
    for (size_t k = 0; k < kRobots; ++k) rewards_[k * m + i] = 0.0f;
    return;
  }
  const Arena& a = *envs_[i];
  double v[kRobots], w[kRobots];
  uint8_t held[kRobots];
  for (int r = 0; r < kRobots; ++r) {
    held[r] = a.outcome[static_cast<size_t>(r)] != Outcome::kMoving ? 1 : 0;
    v[r] = held[r] ? 0.0 : std::clamp(v_in[r], -params_.max_linear, params_.max_linear);
    w[r] = held[r] ? 0.0 : std::clamp(w_in[r], -params_.max_angular, params_.max_angular);
  }
  advance_env(env, v, w, held);
}

void NavEnv::scan_beams(int env, int robot, int beams, float* ranges) const {
  envs_.at(static_cast<size_t>(env))->world.scan_beams(robot, beams, ranges);
}

void NavEnv::advance_env(int env, const double v[kRobots], const double w[kRobots],
                         const uint8_t held[kRobots]) {
  const size_t i = static_cast<size_t>(env);
  const size_t m = envs_.size();
  Arena& a = *envs_[i];
  for (size_t k = 0; k < kRobots; ++k) {
    a.last_v[k] = v[k];
    a.last_w[k] = w[k];
  }
  a.world.advance(v, w, held);
  const int32_t steps = ++episode_step_[i];

  Pose2 poses[kRobots];
  for (int r = 0; r < kRobots; ++r) poses[r] = a.world.pose(r);
  uint8_t wall[kRobots];
  a.world.wall_contacts(wall);
  Outcome next[kRobots];
  const double close2 = params_.collision_distance * params_.collision_distance;
  const double goal2 = params_.goal_radius * params_.goal_radius;
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    next[r] = a.outcome[k];
    rewards_[k * m + i] = 0.0f;
    if (held[r]) continue;
    bool collided = wall[r] != 0;
    for (int o = 0; o < kRobots; ++o) {
      const double dx = poses[r].x - poses[o].x, dy = poses[r].y - poses[o].y;
      if (o != r && dx * dx + dy * dy < close2) collided = true;
    }
    const double gx = poses[r].x - a.goals[r][0], gy = poses[r].y - a.goals[r][1];
    if (collided) {
      next[r] = Outcome::kCollided;
      rewards_[k * m + i] = static_cast<float>(params_.reward_collision);
    } else if (gx * gx + gy * gy < goal2) {
      next[r] = Outcome::kReached;
      a.reached_step[k] = steps;
      rewards_[k * m + i] = static_cast<float>(params_.reward_goal);
    }
  }
  bool any_moving = false;
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    a.outcome[k] = next[r];
    const bool moving = next[r] == Outcome::kMoving;
    any_moving = any_moving || moving;
    agent_done_[k * m + i] = moving ? 0 : 1;
    if (!moving) {  // stopped from this step on: the observation shows no command
      a.last_v[k] = 0.0;
      a.last_w[k] = 0.0;
    }
  }
  observe(env);
  terminal_[i] = any_moving ? 0 : 1;
  episode_done_[i] = (!any_moving || steps >= kEpisodeLength) ? 1 : 0;
  if (episode_done_[i]) {
    double reached = 0, collided = 0, steps_to_goal = 0;
    for (int r = 0; r < kRobots; ++r) {
      const size_t k = static_cast<size_t>(r);
      reached += a.outcome[k] == Outcome::kReached ? 1 : 0;
      collided += a.outcome[k] == Outcome::kCollided ? 1 : 0;
      steps_to_goal += a.reached_step[k];
    }
    double* out = &metrics_[i * spec_.metric_names.size()];
    out[0] = reached / kRobots;
    out[1] = collided / kRobots;
    out[2] = steps_to_goal / kRobots;
  }
}

void NavEnv::observe(int env) {
  const size_t i = static_cast<size_t>(env);
  const size_t m = envs_.size();
  const Arena& a = *envs_[i];
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    float ranges[kBeams];
    a.world.scan(r, ranges);
    build_observation(params_, ranges, a.world.pose(r), a.goals[r], a.last_v[k], a.last_w[k],
                      &observations_[(k * m + i) * kObsDim]);
  }
}

void NavEnv::get_env_rng(int env, uint64_t* out) const {
  envs_[static_cast<size_t>(env)]->rng.get_state(out);
}

void NavEnv::set_env_rng(int env, const uint64_t* words) {
  envs_[static_cast<size_t>(env)]->rng.set_state(words);
}

Pose2 NavEnv::pose(int env, int robot) const {
  return envs_.at(static_cast<size_t>(env))->world.pose(robot);
}

const double* NavEnv::goal(int env, int robot) const {
  return envs_.at(static_cast<size_t>(env))->goals[robot];
}

Outcome NavEnv::outcome(int env, int robot) const {
  return envs_.at(static_cast<size_t>(env))->outcome.at(static_cast<size_t>(robot));
}

}  // namespace cimarl::sim::turtlebot3

namespace cimarl::sim::turtlebot3 {

bool NavEnv::scene(int env, SceneFrame* out) const {
  if (env < 0 || env >= num_envs()) {
    throw std::out_of_range("NavEnv::scene: env " + std::to_string(env) + " not in [0, " +
                            std::to_string(num_envs()) + ")");
  }
  const size_t i = static_cast<size_t>(env);
  const size_t m = envs_.size();
  const Arena& a = *envs_[i];
  *out = SceneFrame{};
  out->x_min = out->y_min = -params_.arena_half;
  out->x_max = out->y_max = params_.arena_half;
  out->walls = true;
  out->step = episode_step_[i];
  out->agents.resize(kRobots);
  out->targets.resize(kRobots);
  for (int r = 0; r < kRobots; ++r) {
    const size_t k = static_cast<size_t>(r);
    const Pose2 p = a.world.pose(r);
    SceneAgent& agent = out->agents[k];
    agent.position = {p.x, p.y};
    agent.radius = params_.body_radius;
    agent.has_heading = true;
    agent.yaw = p.yaw;
    agent.event = a.outcome[k] == Outcome::kReached    ? SceneEvent::kReached
                  : a.outcome[k] == Outcome::kCollided ? SceneEvent::kCollided
                                                       : SceneEvent::kNone;
    // The last scan is in the observation (ranges / range_max), beam b at 2*pi*b/kBeams.
    const float* obs = &observations_[(k * m + i) * kObsDim];
    agent.ray_ends.resize(kBeams);
    for (int b = 0; b < kBeams; ++b) {
      const double range = static_cast<double>(obs[b]) * params_.range_max;
      const double angle = p.yaw + kTwoPi * b / kBeams;
      agent.ray_ends[static_cast<size_t>(b)] = {p.x + range * std::cos(angle),
                                                p.y + range * std::sin(angle)};
    }
    SceneTarget& goal = out->targets[k];
    goal.kind = SceneTarget::Kind::kGoal;
    goal.position = {a.goals[r][0], a.goals[r][1]};
    goal.radius = 0.0;
    goal.reach_radius = params_.goal_radius;
    goal.agent = r;
  }
  return true;
}

}  // namespace cimarl::sim::turtlebot3
