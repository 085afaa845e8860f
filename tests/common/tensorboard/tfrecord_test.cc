// TFRecord framing against known CRC-32C values, and the scan of intact, truncated and
// corrupted record streams.
#include "common/tensorboard/tfrecord.h"

#include <string>

#include <gtest/gtest.h>

#include "common/checksum.h"

namespace cimarl::tfrecord {
namespace {

uint32_t le32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (size_t i = 0; i < 4; ++i) {
    v |= static_cast<uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  }
  return v;
}

TEST(TfRecord, MaskedCrcKnownValues) {
  // The CRC-32C check value, and its mask worked by hand: rotate right by 15 gives
  // 0x2507c60d, plus 0xa282ead8 gives 0xc78ab0e5.
  ASSERT_EQ(crc32c("123456789", 9), 0xE3069283u);
  EXPECT_EQ(mask_crc(0xE3069283u), 0xC78AB0E5u);
  EXPECT_EQ(masked_crc32c("123456789", 9), 0xC78AB0E5u);
  EXPECT_EQ(mask_crc(0), 0xA282EAD8u);
}

TEST(TfRecord, FramingIsLengthCrcPayloadCrc) {
  std::string out;
  append_record("123456789", out);
  ASSERT_EQ(out.size(), kHeaderBytes + 9 + kFooterBytes);
  const std::string length("\x09\0\0\0\0\0\0\0", 8);
  EXPECT_EQ(out.substr(0, 8), length);
  EXPECT_EQ(le32(out, 8), masked_crc32c(length.data(), 8));
  EXPECT_EQ(out.substr(12, 9), "123456789");
  EXPECT_EQ(out.substr(21, 4), std::string("\xE5\xB0\x8A\xC7", 4));  // 0xc78ab0e5, LE
}

std::string three_records() {
  std::string bytes;
  append_record("first", bytes);
  append_record("", bytes);
  append_record(std::string(300, 'x'), bytes);
  return bytes;
}

TEST(TfRecord, ScanReturnsEveryRecord) {
  const std::string bytes = three_records();
  const RecordScan scan = scan_records(bytes);
  EXPECT_EQ(scan.status, ScanStatus::kComplete);
  EXPECT_TRUE(scan.problem.empty());
  ASSERT_EQ(scan.payloads.size(), 3u);
  EXPECT_EQ(scan.payloads[0], "first");
  EXPECT_EQ(scan.payloads[1], "");
  EXPECT_EQ(scan.payloads[2], std::string(300, 'x'));
  EXPECT_EQ(scan.end_offset, bytes.size());
}

TEST(TfRecord, TruncatedTailKeepsTheCompleteRecords) {
  const std::string bytes = three_records();
  const size_t third = 2 * kHeaderBytes + 5 + 2 * kFooterBytes;  // where the third begins
  for (size_t cut = third + 1; cut < bytes.size(); ++cut) {
    const RecordScan scan = scan_records(std::string_view(bytes).substr(0, cut));
    ASSERT_EQ(scan.status, ScanStatus::kTruncatedTail) << "cut at " << cut;
    ASSERT_EQ(scan.payloads.size(), 2u) << "cut at " << cut;
    EXPECT_EQ(scan.end_offset, third);
    EXPECT_NE(scan.problem.find("record 2 at byte " + std::to_string(third)), std::string::npos)
        << scan.problem;
  }
}

TEST(TfRecord, EveryFlippedByteIsDetected) {
  const std::string bytes = three_records();
  for (size_t at = 0; at < bytes.size(); ++at) {
    std::string bad = bytes;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    const RecordScan scan = scan_records(bad);
    ASSERT_EQ(scan.status, ScanStatus::kCorrupt) << "byte " << at;
    EXPECT_NE(scan.problem.find("CRC mismatch"), std::string::npos) << scan.problem;
    EXPECT_LE(scan.end_offset, at);
  }
}

}  // namespace
}  // namespace cimarl::tfrecord
