#include "ros2/cdr.h"

#include <cstring>
#include <limits>

#include <dds/ddsi/ddsi_cdrstream.h>

namespace cimarl::ros2 {
namespace {

// Encapsulation identifiers (DDSI-RTPS 2.3, 10.5), big-endian on the wire.
constexpr uint8_t kCdrBe = 0x00;
constexpr uint8_t kCdrLe = 0x01;
constexpr uint32_t kXcdr1 = 1;

std::string type_label(const dds_topic_descriptor_t* type) {
  return std::string("CDR of ") + type->m_typename;
}

}  // namespace

std::vector<uint8_t> serialize(const dds_topic_descriptor_t* type, const void* sample) {
  dds_ostreamLE_t os;
  dds_ostreamLE_init(&os, 0, kXcdr1);
  if (dds_stream_writeLE(&os, static_cast<const char*>(sample), type->m_ops) == nullptr) {
    dds_ostreamLE_fini(&os);
    throw CdrError(type_label(type) + ": the sample cannot be serialized");
  }
  // As Cyclone's serdata: the body padded to a multiple of 4 with zeros, the number of
  // padding bytes in the options' low two bits (XTypes 1.3, 7.6.3.1.2).
  const uint32_t pad = (4 - os.x.m_index % 4) % 4;
  std::vector<uint8_t> bytes(4 + os.x.m_index + pad, 0);
  bytes[0] = 0x00;
  bytes[1] = kCdrLe;
  bytes[2] = 0x00;
  bytes[3] = static_cast<uint8_t>(pad);
  if (os.x.m_index > 0) std::memcpy(bytes.data() + 4, os.x.m_buffer, os.x.m_index);
  dds_ostreamLE_fini(&os);
  return bytes;
}

void deserialize(const dds_topic_descriptor_t* type, const uint8_t* data, size_t size,
                 void* sample) {
  if (size < 4) {
    throw CdrError(type_label(type) + ": " + std::to_string(size) +
                   " bytes, fewer than the 4 of the encapsulation header");
  }
  if (size - 4 > std::numeric_limits<uint32_t>::max()) {
    throw CdrError(type_label(type) + ": " + std::to_string(size) + " bytes, too large");
  }
  if (data[0] != 0x00 || (data[1] != kCdrLe && data[1] != kCdrBe)) {
    throw CdrError(type_label(type) + ": encapsulation " + std::to_string(data[0]) + "," +
                   std::to_string(data[1]) +
                   " is not CDR_LE (0,1) or CDR_BE (0,0) (XCDR2 is not what ROS 2 sends)");
  }
  const bool little = data[1] == kCdrLe;
  const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  // normalize checks every length against the buffer (and swaps in place), so copy first.
  std::vector<char> body(data + 4, data + size);
  uint32_t offset = 0;
  const uint32_t n = static_cast<uint32_t>(body.size());
  if (dds_stream_normalize_data(body.data(), &offset, n, bswap, kXcdr1, type->m_ops) == nullptr) {
    throw CdrError(type_label(type) + ": " + std::to_string(size) +
                   " bytes do not hold a valid sample of this type (wrong layout or truncated)");
  }
  dds_istream_t is;
  dds_istream_init(&is, n, body.data(), kXcdr1);
  dds_stream_read(&is, static_cast<char*>(sample), type->m_ops);
  dds_istream_fini(&is);
}

}  // namespace cimarl::ros2
