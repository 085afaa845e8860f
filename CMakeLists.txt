cmake_minimum_required(VERSION 3.22)
# C is required: idlc generates C sources for the DDS types.
project(cimarl VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CIMARL_NATIVE "Optimise for the CPU of the building machine (-march=native)" ON)
option(CIMARL_BUILD_TESTS "Build the test suite" ON)
option(CIMARL_BUILD_BENCH "Build the benchmarks" ON)
# The fuzz build (docs/fuzzing.md, bench/fuzz.sh): clang, ASan + UBSan + libFuzzer coverage
# on every target, and only the decoder libraries and tests/fuzz/ (target `fuzzers`).
option(CIMARL_FUZZ "Build the libFuzzer targets of tests/fuzz/ instead of the project" OFF)
if(CIMARL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CIMARL_FUZZ needs clang (CC=clang-14 CXX=clang++-14), not "
                        "${CMAKE_CXX_COMPILER_ID}")
  endif()
  set(CIMARL_BUILD_TESTS OFF)
  set(CIMARL_BUILD_BENCH OFF)
  add_compile_options(-g -fno-omit-frame-pointer -fsanitize=address,undefined
                      -fno-sanitize-recover=all -fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=address,undefined)
  # libFuzzer's convention: decoders read past checksum mismatches (common/checksum.h).
  add_compile_definitions(FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)            # FindProtobuf module: Debian ships no config file
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(CycloneDDS REQUIRED CONFIG)

# Flags for the project's own targets only (generated code and third-party headers are exempt).
add_library(cimarl_warnings INTERFACE)
target_compile_options(cimarl_warnings INTERFACE -Wall -Wextra -Werror -Wno-missing-field-initializers)
add_library(cimarl_opt INTERFACE)
if(CIMARL_NATIVE)
  target_compile_options(cimarl_opt INTERFACE -march=native)
endif()
target_compile_options(cimarl_opt INTERFACE $<$<CONFIG:Release>:-O3>)
target_compile_definitions(cimarl_opt INTERFACE EIGEN_NO_DEBUG EIGEN_DONT_PARALLELIZE)

# Helper: a project library with warnings-as-errors and the optimisation flags.
function(cimarl_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE cimarl_warnings PUBLIC cimarl_opt)
endfunction()

# Helper: a library of generated Protobuf code. Protos are named relative to the root
# (e.g. common/proto/config.proto) and included as "common/proto/config.pb.h".
function(cimarl_proto_library name)
  set(srcs)
  foreach(proto ${ARGN})
    string(REGEX REPLACE "\\.proto$" "" stem ${proto})
    set(cc ${PROJECT_BINARY_DIR}/${stem}.pb.cc)
    set(h ${PROJECT_BINARY_DIR}/${stem}.pb.h)
    add_custom_command(
      OUTPUT ${cc} ${h}
      COMMAND protobuf::protoc --cpp_out=${PROJECT_BINARY_DIR} -I ${PROJECT_SOURCE_DIR}
              ${PROJECT_SOURCE_DIR}/${proto}
      DEPENDS ${PROJECT_SOURCE_DIR}/${proto} protobuf::protoc
      COMMENT "protoc ${proto}")
    list(APPEND srcs ${cc})
  endforeach()
  add_library(${name} STATIC ${srcs})
  target_link_libraries(${name} PUBLIC protobuf::libprotobuf)
  target_include_directories(${name} PUBLIC ${PROJECT_BINARY_DIR})
endfunction()

add_subdirectory(common)
add_subdirectory(nn)
if(CIMARL_FUZZ)
  add_subdirectory(idl)
  add_subdirectory(replay)
  add_subdirectory(learner)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(sim)
add_subdirectory(learner)
add_subdirectory(replay)
add_subdirectory(actor)
add_subdirectory(driver)
add_subdirectory(idl)
add_subdirectory(distributed)
add_subdirectory(ros2)
add_subdirectory(cli)

if(CIMARL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(CIMARL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
