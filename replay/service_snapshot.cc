#include "replay/service_snapshot.h"

#include <cstring>
#include <stdexcept>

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
  put_u64(state, sequences.next_expected.size());
  for (const auto& [id, next] : sequences.next_expected) {
    put_u64(state, id);
    put_u64(state, next);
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

ServiceSnapshot decode_service_snapshot(std::string_view bytes, const TransitionLayout& layout,
                                        int64_t capacity, const std::string& origin) {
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
  SequenceState sequences;
  size_t at = 0;
  sequences.gaps = get_u64(state, at, origin);
  sequences.repeats = get_u64(state, at, origin);
  sequences.restarts = get_u64(state, at, origin);
  const uint64_t workers = get_u64(state, at, origin);
  for (uint64_t i = 0; i < workers; ++i) {
    const uint64_t id = get_u64(state, at, origin);
    sequences.next_expected[static_cast<uint32_t>(id)] = get_u64(state, at, origin);
  }
  ReplayBuffer buffer(layout, capacity);
  buffer.restore(bytes.substr(kStateOffset + state_len + 4), origin);  // checks its own checksums
  return {std::move(sequences), std::move(buffer)};
}

}  // namespace cimarl
