cimarl_library(cimarl_replay replay_buffer.cc service_snapshot.cc request_queue.cc rate_limiter.cc)
target_link_libraries(cimarl_replay PUBLIC cimarl_common)
