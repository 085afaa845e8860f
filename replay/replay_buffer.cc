#include "replay/replay_buffer.h"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "common/checksum.h"

namespace cimarl {

ReplayBuffer::ReplayBuffer(TransitionLayout layout, int64_t capacity)
    : layout_(layout), width_(layout.row_width()), capacity_(capacity) {
  if (capacity <= 0) {
    throw std::invalid_argument("replay capacity " + std::to_string(capacity) + " must be > 0");
  }
  if (layout.n_agents <= 0 || layout.obs_dim <= 0 || layout.act_dim <= 0) {
    throw std::invalid_argument("replay layout needs positive agents, obs and action sizes");
  }
  // A buffer of 2 MiB or more is 2 MiB aligned and advised for transparent huge pages; a
  // smaller one (tests, fuzzing, tiny runs) would only waste the rest of the page.
  constexpr size_t kHugePage = size_t{2} << 20;
  constexpr size_t kCacheLine = 64;
  const size_t bytes = static_cast<size_t>(capacity) * static_cast<size_t>(width_) * sizeof(float);
  const size_t align = bytes >= kHugePage ? kHugePage : kCacheLine;
  const size_t rounded = (bytes + align - 1) / align * align;
  void* p = std::aligned_alloc(align, rounded);
  if (p == nullptr) {
    throw std::runtime_error("replay: cannot allocate " + std::to_string(rounded >> 20) +
                             " MiB for " + std::to_string(capacity) + " transitions");
  }
  // Advice only: without transparent huge pages the buffer works the same, with more faults.
  if (align == kHugePage) ::madvise(p, rounded, MADV_HUGEPAGE);
  data_.reset(static_cast<float*>(p));
}

void ReplayBuffer::Free::operator()(float* p) const { std::free(p); }

void ReplayBuffer::add(const float* rows, int64_t count) {
  append(count, [&](float* dst, int64_t first, int64_t n) {
    std::memcpy(dst, rows + first * width_, static_cast<size_t>(n) * width_ * sizeof(float));
  });
}

void ReplayBuffer::sample_indices(Rng& rng, int count, int64_t* indices) const {
  const auto n = static_cast<uint64_t>(size_);
  for (int i = 0; i < count; ++i) indices[i] = static_cast<int64_t>(rng.below(n));
}

void ReplayBuffer::gather(const int64_t* indices, int count, float* out) const {
  for (int i = 0; i < count; ++i) {
    std::memcpy(out + static_cast<size_t>(i) * width_, row(indices[i]), width_ * sizeof(float));
  }
}

namespace {

// "CIMACRP2": rows of TransitionLayout::kRowFormat 2 (per-agent done and frozen columns).
constexpr uint64_t kSnapshotMagic = 0x32505243414d4943ull;
// "CIMACRP1": row format 1, written by builds before per-agent episode ends; refused by name.
constexpr uint64_t kSnapshotMagicFormat1 = 0x31505243414d4943ull;

struct SnapshotHeader {
  uint64_t magic;
  int32_t n_agents, obs_dim, act_dim, width;
  int64_t capacity, size, next, total_added;
  uint32_t crc;         // over the rows
  uint32_t header_crc;  // over the fields above
};

static_assert(sizeof(SnapshotHeader) == ReplayBuffer::kHeaderBytes);

}  // namespace

std::string ReplayBuffer::serialize() const {
  std::string out = serialize_header();
  out += serialized_rows();
  return out;
}

std::string_view ReplayBuffer::serialized_rows() const {
  return {reinterpret_cast<const char*>(data_.get()),
          static_cast<size_t>(size_) * width_ * sizeof(float)};
}

std::string ReplayBuffer::serialize_header() const {
  SnapshotHeader h{};
  h.magic = kSnapshotMagic;
  h.n_agents = layout_.n_agents;
  h.obs_dim = layout_.obs_dim;
  h.act_dim = layout_.act_dim;
  h.width = width_;
  h.capacity = capacity_;
  h.size = size_;
  h.next = next_;
  h.total_added = total_added_;
  const size_t body = static_cast<size_t>(size_) * width_ * sizeof(float);
  h.crc = crc32c(data_.get(), body);
  h.header_crc = crc32c(&h, offsetof(SnapshotHeader, header_crc));
  return std::string(reinterpret_cast<const char*>(&h), sizeof(h));
}

ReplayBuffer::HeaderInfo ReplayBuffer::read_header(std::string_view bytes,
                                                   const std::string& origin) {
  SnapshotHeader h{};
  if (bytes.size() < sizeof(h)) {
    throw std::runtime_error(origin + ": replay snapshot truncated (" +
                             std::to_string(bytes.size()) + " bytes, header needs " +
                             std::to_string(sizeof(h)) + ")");
  }
  std::memcpy(&h, bytes.data(), sizeof(h));
  if (h.magic == kSnapshotMagicFormat1) {
    throw std::runtime_error(
        origin +
        ": replay snapshot of row format 1 (written by a build before per-agent episode ends; "
        "its rows have no done/frozen columns); this build reads row format " +
        std::to_string(TransitionLayout::kRowFormat) + " only");
  }
  if (h.magic != kSnapshotMagic) throw std::runtime_error(origin + ": not a replay snapshot");
  if (checksum_refused(h.header_crc, crc32c(&h, offsetof(SnapshotHeader, header_crc)))) {
    throw std::runtime_error(origin + ": replay snapshot header corrupted (checksum mismatch)");
  }
  const TransitionLayout layout{h.n_agents, h.obs_dim, h.act_dim};
  // The width of these shapes, in 64 bits: a damaged header's sizes must not overflow.
  const auto positive = [](int32_t v) { return v > 0 && v <= (int32_t{1} << 20); };
  const bool sizes_ok = positive(h.n_agents) && positive(h.obs_dim) && positive(h.act_dim);
  const int64_t width =
      sizes_ok ? int64_t{h.n_agents} * (2 * int64_t{h.obs_dim} + h.act_dim + 3) + 1 : -1;
  if (!sizes_ok || width != h.width) {
    throw std::runtime_error(origin + ": replay snapshot header invalid (agents " +
                             std::to_string(h.n_agents) + ", obs " + std::to_string(h.obs_dim) +
                             ", act " + std::to_string(h.act_dim) + ", row width " +
                             std::to_string(h.width) + ")");
  }
  return {layout, h.capacity, h.size, h.next, h.total_added, h.crc};
}

void ReplayBuffer::restore(std::string_view bytes, const std::string& origin) {
  const HeaderInfo h = read_header(bytes, origin);
  const TransitionLayout& stored = h.layout;
  if (stored != layout_) {
    throw std::runtime_error(origin + ": replay snapshot layout (agents " +
                             std::to_string(stored.n_agents) + ", obs " +
                             std::to_string(stored.obs_dim) + ", act " +
                             std::to_string(stored.act_dim) + ") differs from this run's");
  }
  if (h.size < 0 || h.size > capacity_ || h.size > h.capacity || h.next < 0 ||
      h.next >= std::max<int64_t>(h.capacity, 1)) {
    throw std::runtime_error(origin + ": replay snapshot counters invalid or above capacity " +
                             std::to_string(capacity_));
  }
  // What a buffer can have written (found by tests/fuzz/replay_snapshot): at least the rows it
  // holds were added.
  if (h.total_added < h.size) {
    throw std::runtime_error(origin + ": replay snapshot counters invalid (total_added " +
                             std::to_string(h.total_added) + " below size " +
                             std::to_string(h.size) + ")");
  }
  // Until it is full a ring writes row `size` next; another `next` would overwrite held rows
  // and count rows never written as held (sampled from uninitialised memory).
  if (h.size < h.capacity && h.next != h.size) {
    throw std::runtime_error(origin + ": replay snapshot counters invalid (next " +
                             std::to_string(h.next) + " in a ring of " + std::to_string(h.size) +
                             " rows that is not full)");
  }
  const size_t body = static_cast<size_t>(h.size) * width_ * sizeof(float);
  if (bytes.size() != kHeaderBytes + body) {
    throw std::runtime_error(origin + ": replay snapshot truncated or padded (" +
                             std::to_string(bytes.size()) + " bytes, expected " +
                             std::to_string(kHeaderBytes + body) + ")");
  }
  if (checksum_refused(h.rows_crc, crc32c(bytes.data() + kHeaderBytes, body))) {
    throw std::runtime_error(origin + ": replay snapshot corrupted (checksum mismatch)");
  }
  std::memcpy(data_.get(), bytes.data() + kHeaderBytes, body);
  size_ = h.size;
  // A snapshot from a buffer of another capacity restarts the ring after its rows.
  next_ = (h.capacity == capacity_) ? h.next : (size_ % capacity_);
  total_added_ = h.total_added;
}

}  // namespace cimarl
