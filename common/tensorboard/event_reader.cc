#include "common/tensorboard/event_reader.h"

#include <algorithm>
#include <filesystem>

#include "common/files.h"
#include "common/proto/tensorboard_event.pb.h"

namespace cimarl {

EventFileContents parse_event_file(std::string_view bytes, const std::string& name) {
  EventFileContents out;
  const tfrecord::RecordScan scan = tfrecord::scan_records(bytes);
  out.status = scan.status;
  out.end_offset = scan.end_offset;
  if (!scan.problem.empty()) out.problem = name + ": " + scan.problem;
  tensorboard::Event event;
  size_t offset = 0;
  for (const std::string_view payload : scan.payloads) {
    if (!event.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) {
      out.status = tfrecord::ScanStatus::kCorrupt;
      out.end_offset = offset;
      out.problem = name + ": record " + std::to_string(out.records) + " at byte " +
                    std::to_string(offset) + ": CRCs match but the payload is not an Event";
      break;
    }
    offset += tfrecord::kHeaderBytes + payload.size() + tfrecord::kFooterBytes;
    if (out.records == 0 && event.has_file_version()) out.file_version = event.file_version();
    ++out.records;
    if (!event.has_summary()) continue;
    for (const auto& v : event.summary().value()) {
      if (!v.has_simple_value()) continue;
      out.scalars.push_back({event.step(), event.wall_time(), v.tag(), v.simple_value()});
    }
  }
  return out;
}

EventFileContents read_event_file(const std::string& path) {
  return parse_event_file(read_file(path), path);
}

std::vector<std::string> list_event_files(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() &&
        entry.path().filename().string().rfind("events.out.tfevents.", 0) == 0) {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace cimarl
