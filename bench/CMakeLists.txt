# bench targets
# Particle-world step throughput (Google Benchmark).
add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE cimarl_sim benchmark::benchmark cimarl_warnings)

add_executable(learner_bench learner_bench.cc)
target_link_libraries(learner_bench PRIVATE cimarl_learner benchmark::benchmark cimarl_warnings)
