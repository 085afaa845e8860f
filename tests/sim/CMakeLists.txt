cimarl_test(sim_test
  SOURCES physics_test.cc scenarios_test.cc particle_env_test.cc parity_test.cc cli_test.cc
          scenario_spec_test.cc
  LIBS cimarl_sim nlohmann_json::nlohmann_json)
# cli_test runs the cimarl program.
add_dependencies(sim_test cimarl)
cimarl_test(sim_turtlebot3_test SOURCES turtlebot3_test.cc LIBS cimarl_sim)
cimarl_test(sim_scene_test SOURCES scene_test.cc LIBS cimarl_sim)
