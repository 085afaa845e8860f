cimarl_library(cimarl_actor rollout.cc)
# The actors' networks (nn/policy) only: no algorithm, no learner.
target_link_libraries(cimarl_actor PUBLIC cimarl_policy cimarl_sim cimarl_replay)

# --- distributed roles (owner: system, issue 4): the rollout worker over DDS ---------------
cimarl_library(cimarl_rollout_service rollout_service.cc insert_budget_gate.cc)
target_link_libraries(cimarl_rollout_service PUBLIC cimarl_service_context cimarl_actor
                      cimarl_tensorboard)
# --- end distributed roles ------------------------------------------------------------------
