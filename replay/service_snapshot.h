// The replay service's snapshot file (<run>/replay_service.snapshot): magic "CIMRSVC1", the
// length of the sequence state, the state (gaps, repeats, restarts, then worker id and next
// expected sequence number per worker, then per worker in the same order its batches,
// transitions, gaps, repeats, restarts and policy version; each uint64; snapshots written
// before the per-worker counters existed end after the ids and restore with them 0), its
// CRC-32C, then the ReplayBuffer's own snapshot (header with its checksums, rows).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include "common/worker_sequence.h"
#include "replay/replay_buffer.h"

namespace cimarl {

// What the service keeps of its SequenceTracker (common/dds/validation.h).
struct SequenceState {
  uint64_t gaps = 0, repeats = 0, restarts = 0;
  std::unordered_map<uint32_t, WorkerSequence> workers;  // by worker id
};

// Everything of the file but the rows: write it, then buffer.serialized_rows().
std::string encode_service_snapshot_head(const SequenceState& sequences,
                                         const ReplayBuffer& buffer);

struct ServiceSnapshot {
  SequenceState sequences;
  ReplayBuffer buffer;
};

// The file up to and with the buffer's header (ReplayBuffer::read_header): the first few KB of
// a snapshot are enough (bench/soak_check reads the head a killed replay left).
struct ServiceSnapshotHead {
  SequenceState sequences;
  ReplayBuffer::HeaderInfo buffer{};
  size_t buffer_offset = 0;  // where the ReplayBuffer's bytes start
};
ServiceSnapshotHead decode_service_snapshot_head(std::string_view bytes, const std::string& origin);

// Decodes a whole file into a buffer of `layout` and `capacity`; throws std::runtime_error
// naming `origin` and what is wrong (magic, truncation, checksum, layout, counters).
ServiceSnapshot decode_service_snapshot(std::string_view bytes, const TransitionLayout& layout,
                                        int64_t capacity, const std::string& origin);

}  // namespace cimarl
