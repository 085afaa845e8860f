# bench targets
# Particle-world step throughput (Google Benchmark).
add_executable(sim_bench sim_bench.cc)
target_link_libraries(sim_bench PRIVATE cimarl_sim benchmark::benchmark cimarl_warnings)
