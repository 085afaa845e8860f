# learner tests

# --- nn (owner: nn) -----------------------------------------------------------------------
cimarl_test(nn_test
  SOURCES nn_mlp_test.cc nn_functions_test.cc nn_optim_test.cc nn_no_alloc_test.cc
  LIBS cimarl_nn)
# --- end nn -------------------------------------------------------------------------------

# --- algorithms ---------------------------------------------------------------------------
cimarl_test(learner_test
  SOURCES curiosity_test.cc checkpoint_test.cc actor_critic_test.cc dual_critic_test.cc
          algorithm_info_test.cc agent_done_test.cc nonfinite_test.cc
  LIBS cimarl_learner)
cimarl_test(evaluation_test SOURCES evaluate_test.cc metrics_csv_test.cc
  LIBS cimarl_evaluation cimarl_learner nlohmann_json::nlohmann_json)
# --- end algorithms -----------------------------------------------------------------------

# --- maac: attention critic, policy loss, the algorithm ------------------------------------
cimarl_test(maac_test SOURCES maac_test.cc LIBS cimarl_trainer)
# --- end maac -----------------------------------------------------------------------------
