#include "replay/service_snapshot.h"

#include <cstring>
#include <stdexcept>
#include <vector>

#include "common/checksum.h"

namespace cimarl {
namespace {

constexpr char kMagic[8] = {'C', 'I', 'M', 'R', 'S', 'V', 'C', '1'};
constexpr size_t kStateOffset = 12;  // magic, then the state's length (uint32)

void put_u64(std::string& out, uint64_t v) { out.append(reinterpret_cast<const char*>(&v), 8); }

uint64_t get_u64(std::string_view in, size_t& at, const std::string& origin) {
  if (in.size() < 8 || at > in.size() - 8) {
    throw std::runtime_error(origin + ": replay service state truncated");
  }
  uint64_t v;
  std::memcpy(&v, in.data() + at, 8);
  at += 8;
  return v;
}

}  // namespace

std::string encode_service_snapshot_head(const SequenceState& sequences,
                                         const ReplayBuffer& buffer) {
  std::string state;
  put_u64(state, sequences.gaps);
  put_u64(state, sequences.repeats);
  put_u64(state, sequences.restarts);
  put_u64(state, sequences.workers.size());
  for (const auto& [id, w] : sequences.workers) {
    put_u64(state, id);
    put_u64(state, w.next_expected);
  }
  for (const auto& [id, w] : sequences.workers) {  // same order
    for (const uint64_t field :
         {w.batches, w.transitions, w.gaps, w.repeats, w.restarts, w.policy_version}) {
      put_u64(state, field);
    }
  }
  std::string out(kMagic, sizeof(kMagic));
  const uint32_t len = static_cast<uint32_t>(state.size());
  out.append(reinterpret_cast<const char*>(&len), 4);
  out += state;
  const uint32_t crc = crc32c(state.data(), state.size());
  out.append(reinterpret_cast<const char*>(&crc), 4);
  out += buffer.serialize_header();
  return out;
}

ServiceSnapshotHead decode_service_snapshot_head(std::string_view bytes,
                                                 const std::string& origin) {
  if (bytes.size() < kStateOffset || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error(origin + ": not a replay service snapshot");
  }
  uint32_t state_len;
  std::memcpy(&state_len, bytes.data() + sizeof(kMagic), 4);
  if (kStateOffset + static_cast<size_t>(state_len) + 4 > bytes.size()) {
    throw std::runtime_error(origin + ": replay service snapshot truncated");
  }
  const std::string_view state = bytes.substr(kStateOffset, state_len);
  uint32_t crc;
  std::memcpy(&crc, bytes.data() + kStateOffset + state_len, 4);
  if (checksum_refused(crc, crc32c(state.data(), state.size()))) {
    throw std::runtime_error(origin + ": replay service state corrupted (checksum mismatch)");
  }
  ServiceSnapshotHead head;
  SequenceState& sequences = head.sequences;
  size_t at = 0;
  sequences.gaps = get_u64(state, at, origin);
  sequences.repeats = get_u64(state, at, origin);
  sequences.restarts = get_u64(state, at, origin);
  const uint64_t workers = get_u64(state, at, origin);
  if (workers > state.size() / 16) {
    throw std::runtime_error(origin + ": replay service state truncated (" +
                             std::to_string(workers) + " workers claimed)");
  }
  std::vector<uint32_t> ids;
  for (uint64_t i = 0; i < workers; ++i) {
    const uint64_t id = get_u64(state, at, origin);
    ids.push_back(static_cast<uint32_t>(id));
    sequences.workers[static_cast<uint32_t>(id)].next_expected = get_u64(state, at, origin);
  }
  if (at < state.size()) {  // the per-worker counters, in snapshots since they were added
    for (const uint32_t id : ids) {
      WorkerSequence& w = sequences.workers[id];
      for (uint64_t* field :
           {&w.batches, &w.transitions, &w.gaps, &w.repeats, &w.restarts, &w.policy_version}) {
        *field = get_u64(state, at, origin);
      }
    }
  }
  head.buffer_offset = kStateOffset + state_len + 4;
  head.buffer = ReplayBuffer::read_header(bytes.substr(head.buffer_offset), origin);
  return head;
}

ServiceSnapshot decode_service_snapshot(std::string_view bytes, const TransitionLayout& layout,
                                        int64_t capacity, const std::string& origin) {
  ServiceSnapshotHead head = decode_service_snapshot_head(bytes, origin);
  ReplayBuffer buffer(layout, capacity);
  buffer.restore(bytes.substr(head.buffer_offset), origin);  // checks its own checksums
  return {std::move(head.sequences), std::move(buffer)};
}

}  // namespace cimarl
