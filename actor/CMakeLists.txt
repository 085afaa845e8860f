cimarl_library(cimarl_actor rollout.cc)
# The actors' networks (nn/policy) only: no algorithm, no learner.
target_link_libraries(cimarl_actor PUBLIC cimarl_policy cimarl_sim cimarl_replay)
