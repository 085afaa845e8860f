// What replay knows of one worker's stream of TransitionBatch messages (common/dds/validation.h
// counts it; replay/service_snapshot.h saves it). A plain struct, so that the snapshot code
// needs no DDS.
#pragma once

#include <cstdint>

namespace cimarl {

struct WorkerSequence {
  uint64_t next_expected = 0;  // the sequence number expected next
  uint64_t batches = 0;        // batches observed (repeats included)
  uint64_t transitions = 0;    // transitions in them
  uint64_t gaps = 0, repeats = 0, restarts = 0;
  uint64_t policy_version = 0;  // acting version of the latest batch
};

}  // namespace cimarl
