// The replay service's snapshot file (<run>/replay_service.snapshot): magic "CIMRSVC1", the
// length of the sequence state, the state (gaps, repeats, restarts, then worker id and next
// expected sequence number per worker, each uint64), its CRC-32C, then the ReplayBuffer's
// own snapshot (header with its checksums, rows).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include "replay/replay_buffer.h"

namespace cimarl {

// What the service keeps of its SequenceTracker (common/dds/validation.h).
struct SequenceState {
  uint64_t gaps = 0, repeats = 0, restarts = 0;
  std::unordered_map<uint32_t, uint64_t> next_expected;
};

// Everything of the file but the rows: write it, then buffer.serialized_rows().
std::string encode_service_snapshot_head(const SequenceState& sequences,
                                         const ReplayBuffer& buffer);

struct ServiceSnapshot {
  SequenceState sequences;
  ReplayBuffer buffer;
};

// Decodes a whole file into a buffer of `layout` and `capacity`; throws std::runtime_error
// naming `origin` and what is wrong (magic, truncation, checksum, layout, counters).
ServiceSnapshot decode_service_snapshot(std::string_view bytes, const TransitionLayout& layout,
                                        int64_t capacity, const std::string& origin);

}  // namespace cimarl
