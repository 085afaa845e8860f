// CRC-32C (Castagnoli) of byte ranges: checkpoints, snapshots and weight broadcasts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace cimarl {

// Continues `crc` (start with 0) over `n` bytes at `data`.
uint32_t crc32c(const void* data, size_t n, uint32_t crc = 0);

}  // namespace cimarl
