// The replay service's receipt of a TransitionBatch (distributed/replay_service.cc on_transitions):
// validate, count the sequence, write the rows straight into the ring.
#include <spdlog/spdlog.h>

#include "common/dds/transition_rows.h"
#include "replay/replay_buffer.h"
#include "tests/fuzz/dds_fuzz.h"

using namespace cimarl;
using cimarl::fuzz::fuzz_experiment;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzExperiment& e = fuzz_experiment();
  // State carried across inputs, as in a long-running replay; a small ring so that it wraps.
  static ReplayBuffer ring(e.layout, 7);
  static dds::SequenceTracker sequences;
  static dds::DropCounter drops("fuzz replay");
  fuzz::with_message<cimarl_msg_TransitionBatch>(
      data, size, cimarl_msg_TransitionBatch_desc, [&](const cimarl_msg_TransitionBatch& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, e.shape);
        drops.count(reason, "topic cimarl/transitions");
        if (reason != dds::DropReason::kNone) return;
        const cimarl_msg_TransitionBlock& b = msg.transitions;
        for (uint32_t i = 0; i < b.actions._length; ++i) {
          CIMARL_FUZZ_CHECK(b.actions._buffer[i] >= -dds::kActionRangeSlack &&
                            b.actions._buffer[i] <= 1 + dds::kActionRangeSlack);
        }
        for (uint32_t i = 0; i < b.terminal._length; ++i)
          CIMARL_FUZZ_CHECK(b.terminal._buffer[i] <= 1);
        sequences.observe(msg.worker_id, msg.sequence_number);
        const int64_t before = ring.total_added();
        ring.append(b.count, [&](float* dst, int64_t first, int64_t n) {
          block_range_to_rows(b, e.layout, static_cast<uint32_t>(first), static_cast<uint32_t>(n),
                              dst);
        });
        CIMARL_FUZZ_CHECK(ring.total_added() == before + b.count);
        CIMARL_FUZZ_CHECK(ring.size() <= ring.capacity());
        fuzz::check_accepted_block(b, e.layout);
      });
  return 0;
}
