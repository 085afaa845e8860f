# Scenario files are globbed so that adding a scenario is one file plus one registry line.
file(GLOB particle_scenarios CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/particle/scenarios/*.cc)

cimarl_library(cimarl_sim
  make_env.cc
  particle/world_state.cc
  particle/physics.cc
  particle/scenario_registry.cc
  particle/particle_env.cc
  particle/reference_replay.cc
  ${particle_scenarios})
target_link_libraries(cimarl_sim PUBLIC cimarl_common PRIVATE nlohmann_json::nlohmann_json)
# sqrt without errno handling becomes one vector instruction; no fused multiply-add, as the
# reference computes: results match it operation for operation.
target_compile_options(cimarl_sim PRIVATE -fno-math-errno -ffp-contract=off)
