// CRC-32C (Castagnoli) of byte ranges: checkpoints, snapshots and weight broadcasts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace cimarl {

// Continues `crc` (start with 0) over `n` bytes at `data`.
uint32_t crc32c(const void* data, size_t n, uint32_t crc = 0);

// Whether a file decoder refuses a stored checksum that differs from the computed one: always,
// except in the fuzz build (tests/fuzz/, libFuzzer's FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION),
// which reads on so that mutated files reach the parsers behind their checksums.
inline bool checksum_refused(uint32_t stored, uint32_t computed) {
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  (void)stored;
  (void)computed;
  return false;
#else
  return stored != computed;
#endif
}

}  // namespace cimarl
