// MCAP files (https://mcap.dev/spec, format version 0), the container of rosbag2 (since
// Iron) and Foxglove, written and read here without a library.
//
// Writer: magic, Header, then Schema and Channel records as they are added and messages
// grouped into uncompressed Chunks (CRC-32 of their records), each followed by its Message
// Index records; DataEnd with the data section's CRC; a summary section (Schemas, Channels,
// Statistics, Chunk Indexes, with Summary Offsets) and the Footer with the summary's CRC.
// Reader: checks all of that and reports a truncated or damaged file naming the offset.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace cimarl::ros2 {

class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// CRC-32 (ISO-HDLC, zlib's) as MCAP uses it; continue with the previous value.
uint32_t crc32_iso(const void* data, size_t n, uint32_t crc = 0);

class McapWriter {
 public:
  // Builds the file in memory; close() writes it to `path` atomically. `chunk_bytes`: a
  // chunk is closed once its records reach this size.
  McapWriter(std::string path, const std::string& profile, const std::string& library,
             size_t chunk_bytes = 1 << 20);

  // Schema id (1, 2, ...): `encoding` e.g. "ros2msg", `data` the definition text.
  uint16_t add_schema(const std::string& name, const std::string& encoding,
                      const std::string& data);
  // Channel id (0, 1, ...) of `topic` with messages of `schema_id` in `message_encoding`.
  uint16_t add_channel(uint16_t schema_id, const std::string& topic,
                       const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  // log_time and publish_time in nanoseconds; sequence per channel, counted here.
  void write_message(uint16_t channel_id, uint64_t log_time, uint64_t publish_time,
                     const uint8_t* data, size_t size);
  // Finishes the file and writes it; throws naming the path on failure.
  void close();

  uint64_t message_count() const { return message_count_; }

 private:
  struct ChunkIndex {
    uint64_t start_time, end_time, offset, length;
    std::map<uint16_t, uint64_t> message_index_offsets;
    uint64_t message_index_length, uncompressed_size;
  };
  void flush_chunk();

  std::string path_;
  size_t chunk_bytes_;
  std::string file_;   // everything written so far
  std::string chunk_;  // records of the open chunk
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // log time, offset
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::string schemas_, channels_;  // their records again, for the summary
  uint16_t schema_count_ = 0, channel_count_ = 0;
  std::map<uint16_t, uint64_t> per_channel_;
  std::map<uint16_t, uint32_t> sequence_;
  std::vector<ChunkIndex> chunks_;
  uint64_t message_count_ = 0, start_time_ = UINT64_MAX, end_time_ = 0;
  bool closed_ = false;
};

// What a file holds, after every check passed.
struct McapContents {
  std::string profile, library;
  struct Schema {
    std::string name, encoding, data;
  };
  struct Channel {
    uint16_t schema_id = 0;
    std::string topic, message_encoding;
  };
  struct Message {
    uint16_t channel_id = 0;
    uint32_t sequence = 0;
    uint64_t log_time = 0, publish_time = 0;
    std::string data;
  };
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<Message> messages;  // in file order
  uint64_t chunk_count = 0;
  uint64_t statistics_message_count = 0;  // from the summary's Statistics record
};

// Reads and checks `path`: magic at both ends, every record's length within the file, the
// chunks' CRCs and the data section's and summary's, message indexes pointing at messages of
// their channel, the Statistics' counts. Throws McapError "<path>: ..." naming the offset and
// what is wrong (a truncated file: "truncated at byte N ...").
McapContents read_mcap(const std::string& path);

}  // namespace cimarl::ros2
