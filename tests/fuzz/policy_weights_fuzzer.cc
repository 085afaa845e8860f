// A worker's receipt of PolicyWeights (distributed/rollout_service.cc on_weights): validate against
// its parameter count, then the block into the waiting weights.
#include <algorithm>

#include <spdlog/spdlog.h>

#include "tests/fuzz/dds_fuzz.h"

using namespace cimarl;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzExperiment& e = fuzz::fuzz_experiment();
  static dds::DropCounter drops("fuzz worker");
  static std::vector<float> next_weights(e.num_params);
  fuzz::with_message<cimarl_msg_PolicyWeights>(
      data, size, cimarl_msg_PolicyWeights_desc, [&](const cimarl_msg_PolicyWeights& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, e.num_params);
        drops.count(reason, "topic cimarl/policy_weights");
        if (reason != dds::DropReason::kNone) return;
        CIMARL_FUZZ_CHECK(msg.num_params == e.num_params && msg.params._length == e.num_params);
        std::copy_n(msg.params._buffer, msg.num_params, next_weights.data());
        CIMARL_FUZZ_CHECK(dds::all_finite(next_weights.data(), next_weights.size()));
        CIMARL_FUZZ_CHECK(dds::params_checksum(next_weights.data(), next_weights.size()) ==
                          msg.checksum);
      });
  return 0;
}
