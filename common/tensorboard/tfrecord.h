// TFRecord framing, the container of TensorBoard event files. A record is the payload's
// length as uint64 little-endian, the masked CRC-32C of those 8 bytes, the payload, and
// the masked CRC-32C of the payload.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cimarl::tfrecord {

constexpr size_t kHeaderBytes = 12;  // length + its CRC
constexpr size_t kFooterBytes = 4;   // the payload's CRC

// TFRecord's mask of a CRC: ((crc >> 15) | (crc << 17)) + 0xa282ead8.
uint32_t mask_crc(uint32_t crc);
// The masked CRC-32C of `n` bytes at `data`.
uint32_t masked_crc32c(const void* data, size_t n);

// Appends the framed record of `payload` to `out`.
void append_record(std::string_view payload, std::string& out);

enum class ScanStatus {
  kComplete,       // every byte belongs to a complete, checked record
  kTruncatedTail,  // the last record is incomplete (a crash while writing it)
  kCorrupt,        // a CRC does not match: the bytes from end_offset on are not trusted
};

struct RecordScan {
  std::vector<std::string_view> payloads;  // views into the scanned bytes, in order
  ScanStatus status = ScanStatus::kComplete;
  size_t end_offset = 0;  // where the checked records end
  std::string problem;    // what is wrong at end_offset; empty when complete
};

// Splits `bytes` into records, checking both CRCs of each; stops at the first record that
// is incomplete or fails a check.
RecordScan scan_records(std::string_view bytes);

}  // namespace cimarl::tfrecord
