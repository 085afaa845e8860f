# System tests of the distributed roles (issue 4): in-process, rogue participant,
# multi-process `cimarl launch` with faults, and two network namespaces (netns_test.sh).
cimarl_test(system_test SOURCES inprocess_test.cc inprocess_turtlebot3_test.cc rogue_test.cc
            rogue_flood_test.cc
            secure_test.cc launch_test.cc launch_watchdog_test.cc launch_nonfinite_test.cc
            launch_tensorboard_test.cc
            saturated_learner_test.cc
            LIBS cimarl_replay_service cimarl_learner_service cimarl_rollout_service cimarl_trainer
                 nlohmann_json::nlohmann_json)
add_dependencies(system_test cimarl)

# Needs root and `ip netns`; exits 77 (skipped) otherwise, or fails when CIMARL_REQUIRE_NETNS=1
# (CI, .ci/run, runs as root: there the multi-host path must be tested).
add_test(NAME system.netns COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh $<TARGET_FILE:cimarl>
         ${PROJECT_SOURCE_DIR}/configs/maddpg_simple_spread.pbtxt)
set_tests_properties(system.netns PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 ENVIRONMENT "CYCLONEDDS_URI=")

# Loopback that is loopback: under the built-in configuration nothing from another interface
# reaches a role, repeated Cyclone lines are rate-limited and role logs rotated (root, netns).
add_test(NAME system.loopback COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/loopback_test.sh
         $<TARGET_FILE:cimarl> ${PROJECT_SOURCE_DIR}/configs/maddpg_simple_spread.pbtxt)
set_tests_properties(system.loopback PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 170 ENVIRONMENT "CYCLONEDDS_URI=")

# Many workers on simulated hosts (scale_test.sh, sim_hosts.sh): 4 namespaces on a bridge,
# 8 workers; and a host's link taken down and brought back while another's never comes back.
# Each starts 10 processes: the two never run at the same time on CI's 2 cores.
foreach(mode steady linkdown)
  if(mode STREQUAL "steady")
    set(name system.scale)
  else()
    set(name system.scale_${mode})
  endif()
  add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scale_test.sh $<TARGET_FILE:cimarl>
           ${PROJECT_SOURCE_DIR}/configs/maddpg_simple_spread.pbtxt ${mode} 4 8)
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 170 RESOURCE_LOCK sim_hosts
                       ENVIRONMENT "CYCLONEDDS_URI=")
endforeach()

# Benchmarks of the distributed roles (bench/distributed_bench.sh runs them); defined here,
# not in bench/CMakeLists.txt, so the system owns its benchmarks.
if(CIMARL_BUILD_BENCH)
  add_executable(distributed_weights_bench ${PROJECT_SOURCE_DIR}/bench/distributed_weights_bench.cc)
  target_link_libraries(distributed_weights_bench PRIVATE cimarl_service_context cimarl_learner
                        cimarl_warnings)
  set_target_properties(distributed_weights_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()
