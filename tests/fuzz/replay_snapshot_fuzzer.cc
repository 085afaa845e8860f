// Restoring the replay service's snapshot (replay/service_snapshot.cc, ReplayBuffer::restore):
// what a restarted replay reads from <run>/replay_service.snapshot.
#include <sys/prctl.h>

#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "replay/service_snapshot.h"
#include "tests/fuzz/file_fixtures.h"
#include "tests/fuzz/fuzz_input.h"

using namespace cimarl;

// Every input builds a ReplayBuffer (of 16 rows: cache-line aligned, no huge page); small
// pages in this process all the same, so a change there cannot make each input fault 2 MB.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  ::prctl(PR_SET_THP_DISABLE, 1, 0, 0, 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    ServiceSnapshot s = decode_service_snapshot(bytes, fuzz::kSnapshotLayout,
                                                fuzz::kSnapshotCapacity, "fuzz.snapshot");
    ReplayBuffer& b = s.buffer;
    CIMARL_FUZZ_CHECK(b.size() >= 0 && b.size() <= b.capacity());
    CIMARL_FUZZ_CHECK(b.total_added() >= b.size());
    // The ring goes on where the snapshot left it: a row added now lands after the stored
    // ones (or, when full, replaces one), so no row of unwritten memory is ever sampled.
    const int64_t held = b.size();
    std::vector<float> row(static_cast<size_t>(fuzz::kSnapshotLayout.row_width()), 0.25f);
    b.add(row.data(), 1);
    CIMARL_FUZZ_CHECK(b.size() == std::min<int64_t>(held + 1, b.capacity()));
    if (held < b.capacity()) {
      CIMARL_FUZZ_CHECK(std::memcmp(b.row(held), row.data(), row.size() * sizeof(float)) == 0);
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
