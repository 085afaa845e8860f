# learner tests

# --- algorithms ---------------------------------------------------------------------------
cimarl_test(learner_test
  SOURCES curiosity_test.cc checkpoint_test.cc actor_critic_test.cc dual_critic_test.cc
          algorithm_info_test.cc agent_done_test.cc nonfinite_test.cc
  LIBS cimarl_learner)
cimarl_test(evaluation_test SOURCES evaluate_test.cc metrics_csv_test.cc
  LIBS cimarl_evaluation cimarl_learner nlohmann_json::nlohmann_json)
# --- end algorithms -----------------------------------------------------------------------

# --- maac: policy loss, the algorithm (its critic: tests/nn/) ------------------------------
cimarl_test(maac_test SOURCES maac_test.cc LIBS cimarl_trainer)
# --- end maac -----------------------------------------------------------------------------
