# libFuzzer targets for every decoder of outside input (docs/fuzzing.md). Only in the fuzz
# build: -DCIMARL_FUZZ=ON with clang (CC=clang-14 CXX=clang++-14); bench/fuzz.sh runs them.
# Binaries go to <build>/fuzz/<name>_fuzzer; each links only what its decoder needs.

# DDS messages from fields or from Cyclone's CDR decoding (dds_fuzz.h).
add_library(cimarl_fuzz_dds STATIC dds_fuzz.cc)
target_include_directories(cimarl_fuzz_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cimarl_fuzz_dds PUBLIC cimarl_dds cimarl_warnings)
# The runs the file decoders read for (file_fixtures.h).
add_library(cimarl_fuzz_files STATIC file_fixtures.cc)
target_include_directories(cimarl_fuzz_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cimarl_fuzz_files PUBLIC cimarl_common cimarl_warnings)

add_custom_target(fuzzers)
function(cimarl_fuzzer name)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE ${ARGN} cimarl_warnings)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name}_fuzzer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(fuzzers ${name}_fuzzer)
endfunction()

cimarl_fuzzer(transition_batch cimarl_fuzz_dds cimarl_replay)
cimarl_fuzzer(sample_batch cimarl_fuzz_dds)
cimarl_fuzzer(sample_request cimarl_fuzz_dds)
cimarl_fuzzer(policy_weights cimarl_fuzz_dds)
cimarl_fuzzer(status cimarl_fuzz_dds)
cimarl_fuzzer(insert_budget cimarl_fuzz_dds)
cimarl_fuzzer(worker_progress cimarl_fuzz_dds)
cimarl_fuzzer(checkpoint cimarl_fuzz_files cimarl_learner)
cimarl_fuzzer(replay_snapshot cimarl_fuzz_files cimarl_replay)
cimarl_fuzzer(config_text cimarl_common)
cimarl_fuzzer(set_override cimarl_fuzz_files)
cimarl_fuzzer(event_file cimarl_tensorboard)

# The seed corpus (tests/fuzz/corpus/, committed) is this program's output.
add_executable(fuzz_seed_corpus seed_corpus.cc)
target_link_libraries(fuzz_seed_corpus PRIVATE cimarl_fuzz_dds cimarl_fuzz_files cimarl_learner
                      cimarl_replay cimarl_tensorboard cimarl_warnings)
target_compile_definitions(fuzz_seed_corpus PRIVATE CIMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(fuzz_seed_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
add_dependencies(fuzzers fuzz_seed_corpus)
