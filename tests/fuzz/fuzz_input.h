// The byte formats the fuzz targets read, and their invariant check: little-endian fields taken
// from the front of the input (zeros once it is used up), and the writer the seed generator uses to
// make inputs in the same format.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace cimarl::fuzz {

class FuzzReader {
 public:
  FuzzReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}

  size_t remaining() const { return size_ - at_; }
  bool empty() const { return at_ == size_; }

  template <typename T>
  T get() {
    T v{};
    const size_t n = remaining() < sizeof(T) ? remaining() : sizeof(T);
    std::memcpy(&v, data_ + at_, n);  // a short tail fills the low bytes, the rest stay zero
    at_ += n;
    return v;
  }
  // Up to `n` bytes into `out` (the rest of it left as it is).
  void read_into(void* out, size_t n) {
    if (n > remaining()) n = remaining();
    if (n > 0) std::memcpy(out, data_ + at_, n);
    at_ += n;
  }
  uint8_t u8() { return get<uint8_t>(); }
  uint32_t u32() { return get<uint32_t>(); }
  uint64_t u64() { return get<uint64_t>(); }
  // Any bit pattern: NaN, infinities and denormals included.
  float f32() { return get<float>(); }
  double f64() { return get<double>(); }

  // A u32 length prefix (capped at `max_len` and what is left), then that many bytes.
  std::string string(size_t max_len = 256) {
    size_t n = u32();
    if (n > max_len) n = max_len;
    if (n > remaining()) n = remaining();
    std::string s(reinterpret_cast<const char*>(data_ + at_), n);
    at_ += n;
    return s;
  }
  // Everything not read yet.
  std::string_view rest() {
    std::string_view s(reinterpret_cast<const char*>(data_ + at_), remaining());
    at_ = size_;
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t at_ = 0;
};

class FuzzWriter {
 public:
  template <typename T>
  FuzzWriter& put(T v) {
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
    return *this;
  }
  FuzzWriter& u8(uint8_t v) { return put(v); }
  FuzzWriter& u32(uint32_t v) { return put(v); }
  FuzzWriter& u64(uint64_t v) { return put(v); }
  FuzzWriter& f32(float v) { return put(v); }
  FuzzWriter& f64(double v) { return put(v); }
  FuzzWriter& string(std::string_view s) {
    u32(static_cast<uint32_t>(s.size()));
    bytes_.append(s);
    return *this;
  }
  FuzzWriter& raw(std::string_view s) {
    bytes_.append(s);
    return *this;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// Aborts naming a broken invariant, which libFuzzer reports as a crash with the input.
[[noreturn]] inline void invariant_failed(const char* what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
}
#define CIMARL_FUZZ_CHECK(cond)                           \
  do {                                                    \
    if (!(cond)) ::cimarl::fuzz::invariant_failed(#cond); \
  } while (0)

}  // namespace cimarl::fuzz
