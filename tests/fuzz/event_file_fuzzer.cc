// TensorBoard event files (`cimarl tb-dump FILE`, the report and the tests read them):
// TFRecord framing with CRCs, then each record's Event protobuf.
#include <string_view>

#include "common/tensorboard/event_reader.h"
#include "tests/fuzz/fuzz_input.h"

using namespace cimarl;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const EventFileContents c = parse_event_file(bytes, "fuzz.tfevents");
  CIMARL_FUZZ_CHECK(c.end_offset <= size);
  CIMARL_FUZZ_CHECK((c.status == tfrecord::ScanStatus::kComplete) == c.problem.empty());
  if (c.status == tfrecord::ScanStatus::kComplete) CIMARL_FUZZ_CHECK(c.end_offset == size);
  CIMARL_FUZZ_CHECK(c.records >= 0 && (c.records > 0 || c.scalars.empty()));
  return 0;
}
