#include "common/tensorboard/tfrecord.h"

#include <cstdio>

#include "common/checksum.h"

namespace cimarl::tfrecord {
namespace {

void put_le(uint64_t v, size_t n, std::string& out) {
  for (size_t i = 0; i < n; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

uint64_t get_le(const char* p, size_t n) {
  uint64_t v = 0;
  for (size_t i = 0; i < n; ++i) {
    v |= static_cast<uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  }
  return v;
}

std::string hex(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

uint32_t mask_crc(uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8u; }

uint32_t masked_crc32c(const void* data, size_t n) { return mask_crc(crc32c(data, n)); }

void append_record(std::string_view payload, std::string& out) {
  const size_t start = out.size();
  out.reserve(start + kHeaderBytes + payload.size() + kFooterBytes);
  put_le(payload.size(), 8, out);
  put_le(masked_crc32c(out.data() + start, 8), 4, out);
  out.append(payload);
  put_le(masked_crc32c(payload.data(), payload.size()), 4, out);
}

RecordScan scan_records(std::string_view bytes) {
  RecordScan scan;
  size_t at = 0;
  auto stop = [&](ScanStatus status, const std::string& problem) {
    scan.status = status;
    scan.problem = "record " + std::to_string(scan.payloads.size()) + " at byte " +
                   std::to_string(at) + ": " + problem;
  };
  while (at < bytes.size()) {
    const size_t left = bytes.size() - at;
    if (left < kHeaderBytes) {
      stop(ScanStatus::kTruncatedTail, "truncated header (" + std::to_string(left) + " of " +
                                           std::to_string(kHeaderBytes) + " bytes)");
      break;
    }
    const char* p = bytes.data() + at;
    const uint32_t length_crc = static_cast<uint32_t>(get_le(p + 8, 4));
    if (checksum_refused(length_crc, masked_crc32c(p, 8))) {
      stop(ScanStatus::kCorrupt, "length CRC mismatch (stored " + hex(length_crc) + ", computed " +
                                     hex(masked_crc32c(p, 8)) + ")");
      break;
    }
    const uint64_t length = get_le(p, 8);
    if (length > left - kHeaderBytes || left - kHeaderBytes - length < kFooterBytes) {
      stop(ScanStatus::kTruncatedTail,
           "truncated payload (" + std::to_string(left) + " bytes left of a " +
               std::to_string(length + kHeaderBytes + kFooterBytes) + "-byte record)");
      break;
    }
    const char* payload = p + kHeaderBytes;
    const uint32_t stored = static_cast<uint32_t>(get_le(payload + length, 4));
    const uint32_t computed = masked_crc32c(payload, length);
    if (checksum_refused(stored, computed)) {
      stop(ScanStatus::kCorrupt,
           "payload CRC mismatch (stored " + hex(stored) + ", computed " + hex(computed) + ")");
      break;
    }
    scan.payloads.emplace_back(payload, length);
    at += kHeaderBytes + length + kFooterBytes;
  }
  scan.end_offset = at;
  return scan;
}

}  // namespace cimarl::tfrecord
