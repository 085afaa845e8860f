cimarl_proto_library(cimarl_proto common/proto/config.proto common/proto/tensorboard_event.proto)

cimarl_library(cimarl_common config.cc log.cc checksum.cc files.cc machine.cc run_folder.cc
               thread_pool.cc)
target_link_libraries(cimarl_common PUBLIC cimarl_proto spdlog::spdlog Threads::Threads)
# The algorithms by name and what roles other than the learner know of each (no algorithm code).
cimarl_library(cimarl_algorithm_info algorithm_info.cc)
target_link_libraries(cimarl_algorithm_info PUBLIC cimarl_common)
add_subdirectory(dds)
add_subdirectory(tensorboard)
