// The row layout of one transition, shared by rollout, replay, the wire (TransitionBlock.rows,
// idl/cimarl.idl) and the learner: every hop copies rows as they are.
//
// A row is W = N*O + N*A + N + N*O + N + N + 1 floats:
//   [ obs_1 .. obs_N | act_1 .. act_N | reward_1 .. reward_N | next_obs_1 .. next_obs_N |
//     done_1 .. done_N | frozen_1 .. frozen_N | terminal ]
// so that the first N*O + N*A floats are exactly a centralized critic's input column. Every
// flag is 1.0 or 0.0:
//   done_i    agent i's own episode is over after this step (it reached its goal or collided
//             on this step or before): its target does not bootstrap;
//   frozen_i  agent i's episode was over before this step (it did not act): the row takes no
//             part in agent i's losses;
//   terminal  the env's episode terminated at this step (no agent acts any more).
// Tasks without per-agent ends (the particle tasks) carry done_i = frozen_i = 0.
// The row format before per-agent ends (format 1) had no done/frozen columns; legacy_row_width()
// is its width, so that readers can name what an older build sent or wrote.
#pragma once

#include <cstdint>

namespace cimarl {

struct TransitionLayout {
  // Bumped whenever the columns of a row change (format 1: without done/frozen).
  static constexpr uint32_t kRowFormat = 2;

  int n_agents = 0;
  int obs_dim = 0;
  int act_dim = 0;

  int obs_offset(int agent = 0) const { return agent * obs_dim; }
  int act_offset(int agent = 0) const { return n_agents * obs_dim + agent * act_dim; }
  int reward_offset(int agent = 0) const { return n_agents * (obs_dim + act_dim) + agent; }
  int next_obs_offset(int agent = 0) const {
    return n_agents * (obs_dim + act_dim + 1) + agent * obs_dim;
  }
  int done_offset(int agent = 0) const { return n_agents * (2 * obs_dim + act_dim + 1) + agent; }
  int frozen_offset(int agent = 0) const { return n_agents * (2 * obs_dim + act_dim + 2) + agent; }
  int terminal_offset() const { return n_agents * (2 * obs_dim + act_dim + 3); }
  int row_width() const { return terminal_offset() + 1; }
  // The width of a format-1 row of the same shape.
  int legacy_row_width() const { return n_agents * (2 * obs_dim + act_dim + 1) + 1; }
  int joint_obs_dim() const { return n_agents * obs_dim; }
  int joint_act_dim() const { return n_agents * act_dim; }

  bool operator==(const TransitionLayout& o) const {
    return n_agents == o.n_agents && obs_dim == o.obs_dim && act_dim == o.act_dim;
  }
  bool operator!=(const TransitionLayout& o) const { return !(*this == o); }
};

}  // namespace cimarl
