#include "ros2/mcap.h"

#include <array>
#include <cstring>

#include "common/files.h"

namespace cimarl::ros2 {
namespace {

constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

std::array<uint32_t, 256> make_crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

template <class T>
void put(std::string& out, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_string(std::string& out, const std::string& s) {
  put<uint32_t>(out, static_cast<uint32_t>(s.size()));
  out += s;
}
void put_record(std::string& out, uint8_t op, const std::string& content) {
  out.push_back(static_cast<char>(op));
  put<uint64_t>(out, content.size());
  out += content;
}

// A bounds-checked cursor over one record's content (or the file).
class Cursor {
 public:
  Cursor(const std::string& path, const char* data, uint64_t size, uint64_t base, const char* what)
      : path_(path), data_(data), size_(size), base_(base), what_(what) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) {
      v |= static_cast<T>(static_cast<T>(static_cast<uint8_t>(data_[pos_ + i])) << (8 * i));
    }
    pos_ += sizeof(T);
    return v;
  }
  std::string bytes(uint64_t n) {
    need(n);
    std::string s(data_ + pos_, n);
    pos_ += n;
    return s;
  }
  std::string string() { return bytes(get<uint32_t>()); }
  uint64_t pos() const { return pos_; }
  uint64_t left() const { return size_ - pos_; }
  void need(uint64_t n) const {
    if (n > size_ - pos_) {
      throw McapError(path_ + ": " + what_ + " at byte " + std::to_string(base_) + ": needs " +
                      std::to_string(n) + " more bytes at byte " + std::to_string(base_ + pos_) +
                      ", only " + std::to_string(size_ - pos_) + " left");
    }
  }

 private:
  const std::string& path_;
  const char* data_;
  uint64_t size_, base_, pos_ = 0;
  const char* what_;
};

std::string hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%08x", v);
  return buf;
}

}  // namespace

uint32_t crc32_iso(const void* data, size_t n, uint32_t crc) {
  static const std::array<uint32_t, 256> kTable = make_crc_table();
  const auto* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  for (size_t i = 0; i < n; ++i) crc = kTable[(crc ^ p[i]) & 0xff] ^ (crc >> 8);
  return ~crc;
}

McapWriter::McapWriter(std::string path, const std::string& profile, const std::string& library,
                       size_t chunk_bytes)
    : path_(std::move(path)), chunk_bytes_(chunk_bytes) {
  file_.assign(kMagic, sizeof kMagic);
  std::string header;
  put_string(header, profile);
  put_string(header, library);
  put_record(file_, kHeader, header);
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                const std::string& data) {
  const uint16_t id = ++schema_count_;
  std::string c;
  put<uint16_t>(c, id);
  put_string(c, name);
  put_string(c, encoding);
  put_string(c, data);
  put_record(chunk_, kSchema, c);
  put_record(schemas_, kSchema, c);
  return id;
}

uint16_t McapWriter::add_channel(uint16_t schema_id, const std::string& topic,
                                 const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  const uint16_t id = channel_count_++;
  std::string c;
  put<uint16_t>(c, id);
  put<uint16_t>(c, schema_id);
  put_string(c, topic);
  put_string(c, message_encoding);
  std::string map;
  for (const auto& [k, v] : metadata) {
    put_string(map, k);
    put_string(map, v);
  }
  put_string(c, map);
  put_record(chunk_, kChannel, c);
  put_record(channels_, kChannel, c);
  per_channel_[id] = 0;
  return id;
}

void McapWriter::write_message(uint16_t channel_id, uint64_t log_time, uint64_t publish_time,
                               const uint8_t* data, size_t size) {
  if (closed_) throw McapError(path_ + ": message written after close");
  if (channel_id >= channel_count_) {
    throw McapError(path_ + ": channel " + std::to_string(channel_id) + " was never added");
  }
  if (chunk_index_.empty()) chunk_start_ = log_time, chunk_end_ = log_time;
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  std::string c;
  put<uint16_t>(c, channel_id);
  put<uint32_t>(c, sequence_[channel_id]++);
  put<uint64_t>(c, log_time);
  put<uint64_t>(c, publish_time);
  c.append(reinterpret_cast<const char*>(data), size);
  put_record(chunk_, kMessage, c);
  ++message_count_;
  ++per_channel_[channel_id];
  start_time_ = std::min(start_time_, log_time);
  end_time_ = std::max(end_time_, log_time);
  if (chunk_.size() >= chunk_bytes_) flush_chunk();
}

void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index;
  index.start_time = chunk_index_.empty() ? 0 : chunk_start_;
  index.end_time = chunk_index_.empty() ? 0 : chunk_end_;
  index.offset = file_.size();
  index.uncompressed_size = chunk_.size();
  std::string c;
  put<uint64_t>(c, index.start_time);
  put<uint64_t>(c, index.end_time);
  put<uint64_t>(c, chunk_.size());
  put<uint32_t>(c, crc32_iso(chunk_.data(), chunk_.size()));
  put_string(c, "");  // no compression
  put<uint64_t>(c, chunk_.size());
  c += chunk_;
  put_record(file_, kChunk, c);
  index.length = file_.size() - index.offset;
  const uint64_t indexes_start = file_.size();
  for (const auto& [channel, entries] : chunk_index_) {
    index.message_index_offsets[channel] = file_.size();
    std::string m;
    put<uint16_t>(m, channel);
    put<uint32_t>(m, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      put<uint64_t>(m, time);
      put<uint64_t>(m, offset);
    }
    put_record(file_, kMessageIndex, m);
  }
  index.message_index_length = file_.size() - indexes_start;
  chunks_.push_back(index);
  chunk_.clear();
  chunk_index_.clear();
}

void McapWriter::close() {
  if (closed_) return;
  flush_chunk();
  closed_ = true;
  std::string data_end;
  put<uint32_t>(data_end, crc32_iso(file_.data(), file_.size()));
  put_record(file_, kDataEnd, data_end);

  const uint64_t summary_start = file_.size();
  std::string offsets;
  const auto group = [&](uint8_t op, const std::string& records) {
    if (records.empty()) return;
    std::string so;
    so.push_back(static_cast<char>(op));
    put<uint64_t>(so, file_.size());
    put<uint64_t>(so, records.size());
    file_ += records;
    put_record(offsets, kSummaryOffset, so);
  };
  group(kSchema, schemas_);
  group(kChannel, channels_);
  std::string stats;
  put<uint64_t>(stats, message_count_);
  put<uint16_t>(stats, schema_count_);
  put<uint32_t>(stats, channel_count_);
  put<uint32_t>(stats, 0);  // attachments
  put<uint32_t>(stats, 0);  // metadata
  put<uint32_t>(stats, static_cast<uint32_t>(chunks_.size()));
  put<uint64_t>(stats, message_count_ == 0 ? 0 : start_time_);
  put<uint64_t>(stats, message_count_ == 0 ? 0 : end_time_);
  std::string counts;
  for (const auto& [channel, n] : per_channel_) {
    put<uint16_t>(counts, channel);
    put<uint64_t>(counts, n);
  }
  put_string(stats, counts);
  std::string stats_record;
  put_record(stats_record, kStatistics, stats);
  group(kStatistics, stats_record);
  std::string chunk_indexes;
  for (const ChunkIndex& ci : chunks_) {
    std::string c;
    put<uint64_t>(c, ci.start_time);
    put<uint64_t>(c, ci.end_time);
    put<uint64_t>(c, ci.offset);
    put<uint64_t>(c, ci.length);
    std::string map;
    for (const auto& [channel, offset] : ci.message_index_offsets) {
      put<uint16_t>(map, channel);
      put<uint64_t>(map, offset);
    }
    put_string(c, map);
    put<uint64_t>(c, ci.message_index_length);
    put_string(c, "");
    put<uint64_t>(c, ci.uncompressed_size);  // compressed size: stored as it is
    put<uint64_t>(c, ci.uncompressed_size);
    put_record(chunk_indexes, kChunkIndex, c);
  }
  group(kChunkIndex, chunk_indexes);
  const uint64_t summary_offset_start = file_.size();
  file_ += offsets;
  std::string footer;
  footer.push_back(static_cast<char>(kFooter));
  put<uint64_t>(footer, 20);
  put<uint64_t>(footer, summary_start);
  put<uint64_t>(footer, summary_offset_start);
  file_ += footer;
  const uint32_t summary_crc =
      crc32_iso(file_.data() + summary_start, file_.size() - summary_start);
  put<uint32_t>(file_, summary_crc);
  file_.append(kMagic, sizeof kMagic);
  write_file_atomic(path_, file_);
  file_.clear();
  file_.shrink_to_fit();
}

McapContents read_mcap(const std::string& path) {
  const std::string file = read_file(path);
  const auto fail = [&](uint64_t at, const std::string& why) {
    throw McapError(path + ": byte " + std::to_string(at) + ": " + why);
  };
  if (file.size() < sizeof kMagic || std::memcmp(file.data(), kMagic, sizeof kMagic) != 0) {
    throw McapError(path + ": not an MCAP file (no magic at the start)");
  }
  McapContents out;
  uint64_t pos = sizeof kMagic;
  bool footer_seen = false, data_end_seen = false, in_summary = false;
  uint64_t summary_start = 0, summary_offset_start = 0, footer_at = 0;
  uint32_t summary_crc = 0;
  std::map<uint64_t, std::string> chunk_records;  // chunk offset -> its records
  struct IndexCheck {
    uint64_t chunk_offset;
    uint16_t channel;
    std::vector<std::pair<uint64_t, uint64_t>> entries;
  };
  std::vector<IndexCheck> indexes;
  uint64_t last_chunk = UINT64_MAX;
  int64_t statistics_chunks = -1;

  const auto parse_data_record = [&](uint8_t op, Cursor& c, uint64_t at) {
    if (op == kHeader) {
      out.profile = c.string();
      out.library = c.string();
    } else if (op == kSchema) {
      const uint16_t id = c.get<uint16_t>();
      McapContents::Schema s;
      s.name = c.string();
      s.encoding = c.string();
      s.data = c.string();
      out.schemas[id] = s;
    } else if (op == kChannel) {
      const uint16_t id = c.get<uint16_t>();
      McapContents::Channel ch;
      ch.schema_id = c.get<uint16_t>();
      ch.topic = c.string();
      ch.message_encoding = c.string();
      c.string();  // metadata
      if (ch.schema_id != 0 && out.schemas.count(ch.schema_id) == 0) {
        fail(at, "channel " + std::to_string(id) + " names schema " + std::to_string(ch.schema_id) +
                     ", which comes nowhere before it");
      }
      out.channels[id] = ch;
    } else if (op == kMessage) {
      McapContents::Message m;
      m.channel_id = c.get<uint16_t>();
      m.sequence = c.get<uint32_t>();
      m.log_time = c.get<uint64_t>();
      m.publish_time = c.get<uint64_t>();
      m.data = c.bytes(c.left());
      if (out.channels.count(m.channel_id) == 0) {
        fail(at, "message of channel " + std::to_string(m.channel_id) + ", never defined");
      }
      out.messages.push_back(std::move(m));
    }
  };

  while (!footer_seen) {
    Cursor head(path, file.data() + pos, file.size() - pos, pos, "record");
    if (head.left() < 9) {
      fail(pos, "truncated: a record's opcode and length need 9 bytes, " +
                    std::to_string(head.left()) + " left (the file was cut or not closed)");
    }
    const uint8_t op = head.get<uint8_t>();
    const uint64_t len = head.get<uint64_t>();
    if (len > head.left()) {
      fail(pos, "truncated: record of opcode 0x" + hex32(op).substr(6) + " declares " +
                    std::to_string(len) + " bytes, only " + std::to_string(head.left()) +
                    " left (the file was cut or not closed)");
    }
    const uint64_t content_at = pos + 9;
    Cursor c(path, file.data() + content_at, len, content_at, "record content");
    if (op == kChunk) {
      c.get<uint64_t>();
      c.get<uint64_t>();
      const uint64_t size = c.get<uint64_t>();
      const uint32_t crc = c.get<uint32_t>();
      const std::string compression = c.string();
      if (!compression.empty()) fail(pos, "chunk compressed with '" + compression + "'");
      const uint64_t n = c.get<uint64_t>();
      std::string records = c.bytes(n);
      if (n != size) {
        fail(pos, "chunk of " + std::to_string(n) + " bytes says " + std::to_string(size));
      }
      const uint32_t computed = crc32_iso(records.data(), records.size());
      if (crc != 0 && crc != computed) {
        fail(pos, "chunk CRC " + hex32(computed) + ", stored " + hex32(crc));
      }
      uint64_t p = 0;
      while (p < records.size()) {
        Cursor r(path, records.data() + p, records.size() - p, content_at + p, "chunk record");
        const uint8_t rop = r.get<uint8_t>();
        const uint64_t rlen = r.get<uint64_t>();
        r.need(rlen);
        Cursor rc(path, records.data() + p + 9, rlen, content_at + p + 9, "chunk record content");
        parse_data_record(rop, rc, pos);
        p += 9 + rlen;
      }
      chunk_records[pos] = std::move(records);
      last_chunk = pos;
      ++out.chunk_count;
    } else if (op == kMessageIndex) {
      IndexCheck check;
      check.chunk_offset = last_chunk;
      check.channel = c.get<uint16_t>();
      const uint32_t bytes = c.get<uint32_t>();
      if (bytes % 16 != 0) fail(pos, "message index of " + std::to_string(bytes) + " bytes");
      for (uint32_t i = 0; i < bytes / 16; ++i) {
        const uint64_t t = c.get<uint64_t>();
        check.entries.emplace_back(t, c.get<uint64_t>());
      }
      indexes.push_back(std::move(check));
    } else if (op == kDataEnd) {
      const uint32_t crc = c.get<uint32_t>();
      const uint32_t computed = crc32_iso(file.data(), pos);
      if (crc != 0 && crc != computed) {
        fail(pos, "data section CRC " + hex32(computed) + ", stored " + hex32(crc));
      }
      data_end_seen = true;
      in_summary = true;
    } else if (op == kStatistics) {
      out.statistics_message_count = c.get<uint64_t>();
      c.get<uint16_t>();
      c.get<uint32_t>();
      c.get<uint32_t>();
      c.get<uint32_t>();
      statistics_chunks = c.get<uint32_t>();
    } else if (op == kFooter) {
      summary_start = c.get<uint64_t>();
      summary_offset_start = c.get<uint64_t>();
      summary_crc = c.get<uint32_t>();
      footer_seen = true;
      footer_at = pos;
    } else if (!in_summary) {
      parse_data_record(op, c, pos);
    }
    pos = content_at + len;
  }
  if (!data_end_seen) fail(footer_at, "no DataEnd record before the footer");
  if (file.size() - pos != sizeof kMagic || std::memcmp(file.data() + pos, kMagic, 8) != 0) {
    fail(pos, "truncated or trailing bytes: the closing MCAP magic is not the last 8 bytes");
  }
  if (summary_start != 0 && summary_crc != 0) {
    const uint32_t computed =
        crc32_iso(file.data() + summary_start, footer_at + 1 + 8 + 16 - summary_start);
    if (computed != summary_crc) {
      fail(footer_at, "summary CRC " + hex32(computed) + ", stored " + hex32(summary_crc));
    }
  }
  (void)summary_offset_start;
  for (const IndexCheck& check : indexes) {
    const auto it = chunk_records.find(check.chunk_offset);
    if (it == chunk_records.end()) fail(0, "a message index follows no chunk");
    for (const auto& [time, offset] : check.entries) {
      Cursor r(path, it->second.data(), it->second.size(), check.chunk_offset, "indexed message");
      r.bytes(offset);
      const uint8_t op = r.get<uint8_t>();
      r.get<uint64_t>();
      const uint16_t channel = r.get<uint16_t>();
      r.get<uint32_t>();
      const uint64_t log_time = r.get<uint64_t>();
      if (op != kMessage || channel != check.channel || log_time != time) {
        fail(check.chunk_offset, "message index of channel " + std::to_string(check.channel) +
                                     " points at offset " + std::to_string(offset) +
                                     ", which is not its message");
      }
    }
  }
  if (out.statistics_message_count != out.messages.size() ||
      (statistics_chunks >= 0 && static_cast<uint64_t>(statistics_chunks) != out.chunk_count)) {
    fail(summary_start, "statistics count " + std::to_string(out.statistics_message_count) +
                            " messages, the file holds " + std::to_string(out.messages.size()));
  }
  return out;
}

}  // namespace cimarl::ros2
