# driver tests: the single-process trainer (schedule, CSV, checkpoints, resume, determinism).
cimarl_test(trainer_test SOURCES trainer_test.cc trainer_episodes_test.cc training_driver_test.cc
  LIBS cimarl_trainer nlohmann_json::nlohmann_json)
# The Trainer on the DART TurtleBot3 world: resume and threads determinism (a few seconds).
cimarl_test(trainer_turtlebot3_test SOURCES trainer_turtlebot3_test.cc LIBS cimarl_trainer)
