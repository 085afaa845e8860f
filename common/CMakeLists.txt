cimarl_proto_library(cimarl_proto common/proto/config.proto common/proto/tensorboard_event.proto)

cimarl_library(cimarl_common config.cc log.cc checksum.cc files.cc machine.cc process.cc run_folder.cc
               thread_pool.cc)
target_link_libraries(cimarl_common PUBLIC cimarl_proto spdlog::spdlog Threads::Threads)
# The commit this binary is built from (common/build_info.h): cmake/build_info.cmake runs at
# every build and rewrites the generated header only when the commit or its dirtiness changed.
add_custom_target(cimarl_build_info_values
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/build_info_values.h
          -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/build_info_values.h
  COMMENT "build commit")
cimarl_library(cimarl_build_info build_info.cc)
target_include_directories(cimarl_build_info PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(cimarl_build_info cimarl_build_info_values)
# The algorithms by name and what roles other than the learner know of each (no algorithm code).
cimarl_library(cimarl_algorithm_info algorithm_info.cc)
target_link_libraries(cimarl_algorithm_info PUBLIC cimarl_common)
add_subdirectory(dds)
add_subdirectory(tensorboard)
