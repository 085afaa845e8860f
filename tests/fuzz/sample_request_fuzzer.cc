// The replay service's receipt of a SampleRequest (distributed/replay_service.cc on_request).
#include <spdlog/spdlog.h>

#include "tests/fuzz/dds_fuzz.h"

using namespace cimarl;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzExperiment& e = fuzz::fuzz_experiment();
  static dds::DropCounter drops("fuzz replay");
  fuzz::with_message<cimarl_msg_SampleRequest>(
      data, size, cimarl_msg_SampleRequest_desc, [&](const cimarl_msg_SampleRequest& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity);
        drops.count(reason, "topic cimarl/sample_requests");
        if (reason != dds::DropReason::kNone) return;
        // The work one accepted request can order from replay is bounded.
        CIMARL_FUZZ_CHECK(msg.batch_size >= 1 && msg.batch_size <= dds::kMaxRequestBatchSize);
        CIMARL_FUZZ_CHECK(msg.n_batches >= 1 && msg.n_batches <= dds::kMaxRequestBatches);
      });
  return 0;
}
