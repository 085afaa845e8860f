// The row layout of one transition, shared by rollout, replay, the wire (TransitionBlock.rows,
// idl/cimarl.idl) and the learner: every hop copies rows as they are.
//
// A row is W = N*O + N*A + N + N*O + 1 floats:
//   [ obs_1 .. obs_N | act_1 .. act_N | reward_1 .. reward_N | next_obs_1 .. next_obs_N | terminal
//   ]
// so that the first N*O + N*A floats are exactly a centralized critic's input column; terminal
// is 1.0 (the episode terminated) or 0.0.
#pragma once

#include <cstdint>

namespace cimarl {

struct TransitionLayout {
  int n_agents = 0;
  int obs_dim = 0;
  int act_dim = 0;

  int obs_offset(int agent = 0) const { return agent * obs_dim; }
  int act_offset(int agent = 0) const { return n_agents * obs_dim + agent * act_dim; }
  int reward_offset(int agent = 0) const { return n_agents * (obs_dim + act_dim) + agent; }
  int next_obs_offset(int agent = 0) const {
    return n_agents * (obs_dim + act_dim + 1) + agent * obs_dim;
  }
  int terminal_offset() const { return n_agents * (2 * obs_dim + act_dim + 1); }
  int row_width() const { return terminal_offset() + 1; }
  int joint_obs_dim() const { return n_agents * obs_dim; }
  int joint_act_dim() const { return n_agents * act_dim; }

  bool operator==(const TransitionLayout& o) const {
    return n_agents == o.n_agents && obs_dim == o.obs_dim && act_dim == o.act_dim;
  }
  bool operator!=(const TransitionLayout& o) const { return !(*this == o); }
};

}  // namespace cimarl
