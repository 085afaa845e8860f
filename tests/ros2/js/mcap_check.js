// The independent reader of tests/ros2/mcap_test.cc: an MCAP file read with @mcap/core (the
// summary, chunk indexes, message indexes and every CRC: the indexed reader, then the
// stream reader over the whole file, then the data section's CRC) and every message decoded
// with Foxglove's ROS 2 codec from the file's own ros2msg schema.
//
//   node mcap_check.js FILE   prints one JSON object: counts per topic, the first message of
//                             each topic decoded (inf and nan as strings), and problems
// Exit 1 on any problem.
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const { crc32 } = require("@foxglove/crc");

function plain(v) {
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (typeof v === "number" && !Number.isFinite(v)) return String(v);
  if (typeof v === "bigint") return Number(v);
  if (v !== null && typeof v === "object") {
    const o = {};
    for (const k of Object.keys(v)) o[k] = plain(v[k]);
    return o;
  }
  return v;
}

async function main(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  const problems = [];
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const out = {
    profile: reader.header.profile,
    chunks: reader.chunkIndexes.length,
    statistics_messages: reader.statistics ? Number(reader.statistics.messageCount) : -1,
    schemas: {},
    topics: {},
    first: {},
    decoded: 0,
    problems,
  };
  const readers = new Map();
  for (const [id, ch] of reader.channelsById) {
    const schema = reader.schemasById.get(ch.schemaId);
    out.schemas[ch.topic] = `${schema.name} ${schema.encoding} ${ch.messageEncoding}`;
    if (schema.encoding !== "ros2msg" || ch.messageEncoding !== "cdr") {
      problems.push(`${ch.topic}: schema encoding ${schema.encoding}, message encoding ${ch.messageEncoding}`);
    }
    const text = new TextDecoder().decode(schema.data);
    readers.set(id, new MessageReader(parse(text, { ros2: true })));
    out.topics[ch.topic] = 0;
  }
  let lastTime = -1n;
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    if (m.logTime < lastTime) problems.push(`${ch.topic}: log time goes back at ${m.logTime}`);
    lastTime = m.logTime;
    ++out.topics[ch.topic];
    try {
      const r = readers.get(m.channelId);
      const msg = r.readMessage(m.data);
      const padding = m.data[3] & 3;
      if (r.lastReadByteLength() !== m.data.length - padding) {
        problems.push(`${ch.topic}: ${m.data.length} bytes, ${r.lastReadByteLength()} decoded`);
      }
      if (msg.header && msg.header.stamp) {
        const t = BigInt(msg.header.stamp.sec) * 1000000000n + BigInt(msg.header.stamp.nanosec);
        if (t !== m.logTime) problems.push(`${ch.topic}: stamp ${t}, log time ${m.logTime}`);
      }
      if (!(ch.topic in out.first)) out.first[ch.topic] = plain(msg);
      ++out.decoded;
    } catch (e) {
      problems.push(`${ch.topic}: ${e.message}`);
    }
  }
  // The whole file as a stream: every record, chunk CRCs again, the footer.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  let streamed = 0, dataEnd;
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Message") ++streamed;
    if (rec.type === "DataEnd") dataEnd = rec;
  }
  if (!stream.done()) problems.push("the stream reader did not reach the end of the file");
  out.streamed_messages = streamed;
  // DataEnd's CRC covers everything before it (magic and header included).
  const dataEndOffset = Number(reader.dataEndOffset);
  if (!dataEnd || dataEnd.dataSectionCrc === 0) problems.push("no data section CRC");
  else if (crc32(bytes.subarray(0, dataEndOffset)) !== dataEnd.dataSectionCrc) {
    problems.push("data section CRC does not match");
  }
  if (reader.footer.summaryCrc === 0) problems.push("no summary CRC");
  for (const ci of reader.chunkIndexes) {
    if (ci.messageIndexOffsets.size === 0) problems.push(`chunk at ${ci.chunkStartOffset}: no message index`);
  }
  console.log(JSON.stringify(out));
  process.exit(problems.length === 0 ? 0 : 1);
}

if (process.argv.length !== 3) {
  console.error("usage: mcap_check.js FILE");
  process.exit(2);
}
main(process.argv[2]).catch((e) => {
  console.log(JSON.stringify({ problems: [`@mcap/core: ${e.message}`] }));
  process.exit(1);
});
