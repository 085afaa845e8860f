// Process-wide allocator settings for DDS traffic. Cyclone allocates and frees a buffer per
// sample (serialised data on write, sequences of loaned samples on take); with glibc's
// defaults the heap grows and is trimmed back on almost every 50 KB sample, and page faults
// then cost 4-10x in throughput (measured with bench/dds_bench, see docs/dds.md).
#pragma once

#include <cstddef>

namespace cimarl::dds {

// Keeps up to `retained_bytes` of freed heap instead of returning it to the kernel, and
// serves blocks below it from the heap rather than fresh mmaps. Call once at the start of a
// process's main(), before threads start; returns false if glibc refused a setting.
bool configure_allocator_for_dds(size_t retained_bytes = 64u << 20);

}  // namespace cimarl::dds
