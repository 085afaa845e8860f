// Reads a TensorBoard event file back: every record's CRCs checked, the Events decoded
// into scalar points. Used by `cimarl tb-dump` and the tests.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/tensorboard/tfrecord.h"

namespace cimarl {

struct ScalarPoint {
  int64_t step = 0;
  double wall_time = 0;
  std::string tag;
  float value = 0;
};

struct EventFileContents {
  std::string file_version;          // of the first record ("brain.Event:2"); empty if none
  int64_t records = 0;               // complete, checked records (the file_version one included)
  std::vector<ScalarPoint> scalars;  // in file order
  tfrecord::ScanStatus status = tfrecord::ScanStatus::kComplete;
  size_t end_offset = 0;  // bytes read up to the problem, or the file size
  std::string problem;    // "<name>: record k at byte N: ..."; empty when complete
};

// Decodes the records in `bytes`; `name` (the file) goes into the problem message. A record
// whose CRCs match but whose payload is not an Event counts as corruption.
EventFileContents parse_event_file(std::string_view bytes, const std::string& name);
// Reads and decodes a file; throws std::runtime_error naming it if it cannot be read.
EventFileContents read_event_file(const std::string& path);

// The event files (events.out.tfevents.*) in `dir`, sorted by name (so by start time).
std::vector<std::string> list_event_files(const std::string& dir);

}  // namespace cimarl
