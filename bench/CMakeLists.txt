# bench targets
# Particle-world step throughput (Google Benchmark).
add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE cimarl_sim benchmark::benchmark cimarl_warnings)

add_executable(learner_bench learner_bench.cc)
target_link_libraries(learner_bench PRIVATE cimarl_learner benchmark::benchmark cimarl_warnings)

# Judges a bench/soak.sh record (status.jsonl, kills, memory) against the spec's fault promises.
add_executable(soak_check soak_check.cc)
target_link_libraries(soak_check PRIVATE cimarl_replay cimarl_learner cimarl_common
                      CLI11::CLI11 nlohmann_json::nlohmann_json cimarl_warnings)
add_test(NAME bench.soak_check COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak_check_test.sh
         $<TARGET_FILE:soak_check>)
