# cimarl_dds: the transport layer over Cyclone DDS (docs/dds.md).
cimarl_library(cimarl_dds
  allocator.cc error.cc dds_config.cc participant.cc security.cc topics.cc endpoint.cc messages.cc
  loopback_sockets.cc dds_log.cc
  validation.cc)
target_link_libraries(cimarl_dds PUBLIC cimarl_idl CycloneDDS::ddsc cimarl_common)

# Transition throughput writer -> reader in two processes (bench/dds_vs_ddsperf.sh).
# Defined here, not in bench/CMakeLists.txt, so the transport layer owns its benchmark.
if(CIMARL_BUILD_BENCH)
  add_executable(dds_bench ${CMAKE_CURRENT_SOURCE_DIR}/../../bench/dds_bench.cc)
  target_link_libraries(dds_bench PRIVATE cimarl_dds cimarl_warnings)
  set_target_properties(dds_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endif()
