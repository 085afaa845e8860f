# learner tests

# --- algorithms ---------------------------------------------------------------------------
cimarl_test(learner_test
  SOURCES curiosity_test.cc checkpoint_test.cc actor_critic_test.cc dual_critic_test.cc
          algorithm_info_test.cc agent_done_test.cc nonfinite_test.cc
  LIBS cimarl_learner)
cimarl_test(trainer_test SOURCES trainer_test.cc trainer_episodes_test.cc evaluate_test.cc
  metrics_csv_test.cc
  LIBS cimarl_trainer nlohmann_json::nlohmann_json)
# The Trainer on the DART TurtleBot3 world: resume and threads determinism (a few seconds).
cimarl_test(trainer_turtlebot3_test SOURCES trainer_turtlebot3_test.cc LIBS cimarl_trainer)
# --- end algorithms -----------------------------------------------------------------------

# --- maac: policy loss, the algorithm (its critic: tests/nn/) ------------------------------
cimarl_test(maac_test SOURCES maac_test.cc LIBS cimarl_trainer)
# --- end maac -----------------------------------------------------------------------------
