// The learner's receipt of a SampleBatch (distributed/learner_service.cc on_batch): validate with
// the batch size it asked for, then the rows into one batch slot (one copy).
#include <spdlog/spdlog.h>

#include <cstring>
#include <vector>

#include "tests/fuzz/dds_fuzz.h"

using namespace cimarl;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzExperiment& e = fuzz::fuzz_experiment();
  static dds::DropCounter drops("fuzz learner");
  fuzz::with_message<cimarl_msg_SampleBatch>(
      data, size, cimarl_msg_SampleBatch_desc, [&](const cimarl_msg_SampleBatch& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, e.layout, e.batch_size);
        drops.count(reason, "topic cimarl/sample_batches");
        if (reason != dds::DropReason::kNone) return;
        CIMARL_FUZZ_CHECK(msg.transitions.count == e.batch_size);
        fuzz::check_accepted_block(msg.transitions, e.layout);
        // Exactly one slot of batch_size rows, as the learner holds them.
        std::vector<float> slot(static_cast<size_t>(e.batch_size) * e.layout.row_width());
        CIMARL_FUZZ_CHECK(msg.transitions.rows._length == slot.size());
        std::memcpy(slot.data(), msg.transitions.rows._buffer, slot.size() * sizeof(float));
        CIMARL_FUZZ_CHECK(
            fuzz::same_rows(slot.data(), msg.transitions.rows._buffer, e.batch_size, e.layout));
      });
  return 0;
}
