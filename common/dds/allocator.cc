#include "common/dds/allocator.h"

#include <malloc.h>

namespace cimarl::dds {

bool configure_allocator_for_dds(size_t retained_bytes) {
  const int bytes = static_cast<int>(retained_bytes);
  bool ok = mallopt(M_TRIM_THRESHOLD, bytes) == 1;
  ok = mallopt(M_TOP_PAD, bytes / 4) == 1 && ok;
  ok = mallopt(M_MMAP_THRESHOLD, 4 << 20) == 1 && ok;  // 1 MB weights stay on the heap too
  return ok;
}

}  // namespace cimarl::dds
