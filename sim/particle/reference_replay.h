// Parity with the original Python MPE: loads episodes recorded from it (the format of
// shared/testdata/mpe_simple_spread_reference.json), replays their actions from their
// initial states in simple_spread and measures the largest differences.
#pragma once

#include <string>
#include <vector>

namespace cimarl::sim::particle {

struct ReferenceStep {
  std::vector<double> action;             // [agent][5]
  std::vector<double> agent_pos;          // [agent][2], after the step
  std::vector<double> agent_vel;          // [agent][2]
  std::vector<double> obs;                // [agent][obs_dim]
  std::vector<double> reward;             // [agent], including the reference's self-collisions
  std::vector<int> collisions_incl_self;  // [agent]
  double sum_min_dist = 0.0;
  int occupied_landmarks = 0;
};

struct ReferenceCase {
  std::string kind;
  std::vector<double> agent_pos, agent_vel, landmark_pos;  // initial state, [entity][2]
  std::vector<double> initial_obs;                         // [agent][obs_dim]
  std::vector<ReferenceStep> steps;
};

// Reads and validates a reference file; throws std::runtime_error naming the file, the
// case, the step and the key that is missing or malformed.
std::vector<ReferenceCase> load_reference(const std::string& path);

// Largest absolute differences of one replayed case against its recording.
struct CaseReport {
  std::string kind;
  int steps = 0;
  double pos = 0, vel = 0, obs = 0, reward = 0, sum_min_dist = 0;  // includes initial_obs
  int count_mismatches = 0;  // steps whose collisions_incl_self or occupied_landmarks differ
  double max_abs_error() const;
};

std::vector<CaseReport> replay_reference(const std::vector<ReferenceCase>& cases);

}  // namespace cimarl::sim::particle
