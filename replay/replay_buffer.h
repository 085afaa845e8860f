// Ring buffer of transitions with uniform sampling with replacement.
// Storage is one preallocated block of capacity x row_width floats; neither add nor
// sample allocates.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "common/random.h"
#include "common/transition.h"

namespace cimarl {

class ReplayBuffer {
 public:
  ReplayBuffer(TransitionLayout layout, int64_t capacity);

  const TransitionLayout& layout() const { return layout_; }
  int64_t capacity() const { return capacity_; }
  int64_t size() const { return size_; }
  // Transitions ever added (including those overwritten since).
  int64_t total_added() const { return total_added_; }

  // Appends `count` rows (layout().row_width() floats each); the oldest are overwritten.
  void add(const float* rows, int64_t count);

  // Appends `count` rows written in place: write(dst, first, n) fills rows first..first+n-1
  // of the appended ones into dst (contiguous; called once, or twice when the ring wraps).
  template <typename Write>
  void append(int64_t count, Write write) {
    int64_t done = 0;
    while (done < count) {
      const int64_t chunk = std::min(count - done, capacity_ - next_);
      write(data_.get() + next_ * width_, done, chunk);
      done += chunk;
      next_ = (next_ + chunk) % capacity_;
      size_ = std::min(capacity_, size_ + chunk);
      total_added_ += chunk;
    }
  }

  // Draws `count` indices uniformly with replacement from [0, size()).
  void sample_indices(Rng& rng, int count, int64_t* indices) const;

  // The stored row at `index` (0 <= index < size()).
  const float* row(int64_t index) const { return data_.get() + index * width_; }

  // Copies rows `indices` into `out` as row-major count x row_width.
  void gather(const int64_t* indices, int count, float* out) const;

  // Serialises the contents (layout, counters, rows) with a checksum; restore() verifies
  // the checksum and the layout and throws std::runtime_error naming `origin` otherwise.
  std::string serialize() const;
  // serialize() in two pieces without copying the rows: the header, then a view of the
  // stored rows (valid until the buffer changes). header + rows == serialize().
  std::string serialize_header() const;
  std::string_view serialized_rows() const;
  void restore(std::string_view bytes, const std::string& origin);

  // What a serialize() header says, read from the first bytes of a snapshot (the rows need
  // not be there); throws std::runtime_error naming `origin` if the header is short, not a
  // replay snapshot or fails its checksum.
  struct HeaderInfo {
    TransitionLayout layout;
    int64_t capacity, size, next, total_added;
    uint32_t rows_crc;
  };
  static constexpr size_t kHeaderBytes = 64;
  static HeaderInfo read_header(std::string_view bytes, const std::string& origin);

 private:
  TransitionLayout layout_;
  int width_;
  int64_t capacity_;
  int64_t size_ = 0;
  int64_t next_ = 0;
  int64_t total_added_ = 0;
  struct Free {
    void operator()(float* p) const;
  };
  // Uninitialised; from 2 MiB on, 2 MiB aligned and advised for transparent huge pages: pages
  // are touched as rows arrive, a few hundred faults per GB instead of a quarter million.
  std::unique_ptr<float[], Free> data_;
};

}  // namespace cimarl
