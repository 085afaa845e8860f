// The replay service's receipt of a TransitionBatch (distributed/replay_service.cc on_transitions):
// validate, count the sequence, copy the rows straight into the ring.
#include <spdlog/spdlog.h>

#include <algorithm>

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
  const TransitionLayout& l = e.layout;
  // State carried across inputs, as in a long-running replay; a small ring so that it wraps.
  static ReplayBuffer ring(l, 7);
  static dds::SequenceTracker sequences;
  static dds::DropCounter drops("fuzz replay");
  fuzz::with_message<cimarl_msg_TransitionBatch>(
      data, size, cimarl_msg_TransitionBatch_desc, [&](const cimarl_msg_TransitionBatch& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, l);
        drops.count(reason, "topic cimarl/transitions");
        if (reason != dds::DropReason::kNone) return;
        const cimarl_msg_TransitionBlock& b = msg.transitions;
        fuzz::check_accepted_block(b, l);
        const size_t width = static_cast<size_t>(l.row_width());
        for (size_t i = 0; i < b.count; ++i) {
          const float* actions = b.rows._buffer + i * width + l.act_offset();
          for (int k = 0; k < l.joint_act_dim(); ++k) {
            CIMARL_FUZZ_CHECK(actions[k] >= -dds::kActionRangeSlack &&
                              actions[k] <= 1 + dds::kActionRangeSlack);
          }
        }
        sequences.observe(msg.worker_id, msg.sequence_number);
        const int64_t before = ring.total_added();
        ring.add(b.rows._buffer, b.count);
        CIMARL_FUZZ_CHECK(ring.total_added() == before + b.count);
        CIMARL_FUZZ_CHECK(ring.size() <= ring.capacity());
        // The ring holds the block's last rows as received: transition t at t % capacity.
        const int64_t after = ring.total_added();
        for (int64_t t = std::max(before, after - ring.capacity()); t < after; ++t) {
          CIMARL_FUZZ_CHECK(fuzz::same_rows(ring.row(t % ring.capacity()),
                                            b.rows._buffer + (t - before) * width, 1, l));
        }
      });
  return 0;
}
