// Reading a checkpoint as train --resume, eval, render, report and the learner do
// (learner/checkpoint.cc, cli/train_commands.cc config_of, Algorithm::load): the envelope,
// the protobuf payload, the embedded config, then the state into an algorithm of the run.
#include <memory>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "common/config.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"
#include "tests/fuzz/file_fixtures.h"
#include "tests/fuzz/fuzz_input.h"

using namespace cimarl;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static std::vector<std::unique_ptr<Algorithm>> algorithms = [] {
    std::vector<std::unique_ptr<Algorithm>> v;
    for (const char* a : fuzz::kCheckpointAlgorithms) {
      v.push_back(make_algorithm(fuzz::checkpoint_config(a), fuzz::kCheckpointLayout));
    }
    return v;
  }();
  if (size == 0) return 0;
  Algorithm& algorithm = *algorithms[data[0] % algorithms.size()];
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  proto::Checkpoint ckpt;
  try {
    ckpt = decode_checkpoint(bytes, "fuzz.pb");
  } catch (const CheckpointError&) {
    return 0;
  }
  try {
    const config::ExperimentConfig cfg = parse_config_text(ckpt.config_text(), "embedded config");
    validate(cfg, "embedded config");
  } catch (const ConfigError&) {
    // Refused with a message; a damaged config does not stop the state being looked at here.
  }
  try {
    algorithm.load(ckpt.learner());
  } catch (const std::runtime_error&) {
    return 0;
  }
  // A loaded state saves back to the sizes this run has.
  proto::LearnerState again;
  algorithm.save(&again);
  CIMARL_FUZZ_CHECK(again.updates() == ckpt.learner().updates());
  CIMARL_FUZZ_CHECK(algorithm.policy().block().size() > 0);
  return 0;
}
