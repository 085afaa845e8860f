cimarl_library(cimarl_replay replay_buffer.cc service_snapshot.cc request_queue.cc)
target_link_libraries(cimarl_replay PUBLIC cimarl_common)

# --- distributed roles (owner: system, issue 4): the replay service over DDS ---------------
cimarl_library(cimarl_replay_service replay_service.cc)
target_link_libraries(cimarl_replay_service PUBLIC cimarl_service_context cimarl_replay)
# --- end distributed roles ------------------------------------------------------------------
