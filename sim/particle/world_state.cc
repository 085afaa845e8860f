#include "sim/particle/world_state.h"

namespace cimarl::sim::particle {

WorldState::WorldState(int envs, int agents, int landmarks)
    : num_envs(envs),
      n_agents(agents),
      n_landmarks(landmarks),
      agent_px(static_cast<size_t>(agents) * envs, 0.0),
      agent_py(agent_px.size(), 0.0),
      agent_vx(agent_px.size(), 0.0),
      agent_vy(agent_px.size(), 0.0),
      landmark_px(static_cast<size_t>(landmarks) * envs, 0.0),
      landmark_py(landmark_px.size(), 0.0) {}

}  // namespace cimarl::sim::particle
