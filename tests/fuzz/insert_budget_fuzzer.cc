// A worker's receipt of replay's InsertBudget (distributed/rollout_service.cc on_budget):
// validate, then the budget used.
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
  fuzz::with_message<cimarl_msg_InsertBudget>(
      data, size, cimarl_msg_InsertBudget_desc, [&](const cimarl_msg_InsertBudget& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity);
        drops.count(reason, "topic cimarl/insert_budget");
        if (reason != dds::DropReason::kNone) return;
        CIMARL_FUZZ_CHECK(msg.budget < dds::kMaxCount);
      });
  return 0;
}
