// The independent side of the ROS 2 layout tests (tests/ros2/wire_test.cc): ROS 2 CDR as
// Foxglove encodes and decodes it (@foxglove/rosmsg2-serialization), with the message
// definitions of ROS 2 Humble and Jazzy (@foxglove/rosmsg-msgs-common).
//
//   node ros2_codec.js gen OUT.json TYPE...   values for each type (two cases: sequences
//                                             filled and empty), encoded by Foxglove
//   node ros2_codec.js check IN.json          every case's hex decodes to its value
// Types are ROS 2 names (geometry_msgs/msg/Twist). Exit 1 on any mismatch, naming it.
"use strict";
const fs = require("fs");
const { MessageReader, MessageWriter } = require("@foxglove/rosmsg2-serialization");
const common = require("@foxglove/rosmsg-msgs-common");

const DISTROS = ["ros2humble", "ros2jazzy"];

function shortName(rosName) {
  const m = /^([A-Za-z0-9_]+)\/msg\/([A-Za-z0-9_]+)$/.exec(rosName);
  if (!m) throw new Error(`type '${rosName}': expected package/msg/Name`);
  return `${m[1]}/${m[2]}`;
}

// The root definition and everything it uses, as MessageReader/Writer take them.
function definitions(distro, rosName) {
  const defs = common[distro];
  const root = defs[shortName(rosName)];
  if (!root) throw new Error(`type '${rosName}' is not a ${distro} message`);
  const out = [root];
  const seen = new Set([root.name]);
  for (let i = 0; i < out.length; ++i) {
    for (const f of out[i].definitions) {
      if (!f.isComplex || seen.has(f.type)) continue;
      const d = defs[f.type];
      if (!d) throw new Error(`${rosName}: field type ${f.type} not in ${distro}`);
      seen.add(f.type);
      out.push(d);
    }
  }
  // Nested definitions are looked up by name without the root's name.
  return out.map((d, k) => (k === 0 ? { ...d, name: undefined } : d));
}

// Values that exercise every byte: signs, full float64 mantissas, float32-exact values.
function generate(defs, typeName, filled, counter) {
  const def = typeName === undefined ? defs[0] : defs.find((d) => d.name === typeName);
  const out = {};
  const prim = (type) => {
    const c = ++counter.n;
    const sign = c % 2 === 1 ? -1 : 1;
    switch (type) {
      case "bool": return c % 2 === 1;
      case "int8": return sign * (c % 100);
      case "uint8": case "byte": case "char": return (c * 37) % 256;
      case "int16": return sign * ((c * 97) % 30000);
      case "uint16": return (c * 977) % 65000;
      case "int32": return sign * c * 1000003;
      case "uint32": return 4000000000 - c;
      case "float32": return Math.fround(sign * (c / 3 + 0.5));
      case "float64": return sign * (c / 3 + 1e-9 * c);
      case "string": return `s${c}_tb3`;
      case "time": case "duration": return { sec: sign * c, nanosec: (c * 1000003) % 1000000000 };
      default: throw new Error(`primitive type ${type} not handled`);
    }
  };
  for (const f of def.definitions) {
    if (f.isConstant) continue;
    const one = () => (f.isComplex ? generate(defs, f.type, filled, counter) : prim(f.type));
    if (f.isArray) {
      const n = f.arrayLength !== undefined ? f.arrayLength : filled ? (f.isComplex ? 2 : 3) : 0;
      out[f.name] = Array.from({ length: n }, one);
    } else {
      out[f.name] = one();
    }
  }
  return out;
}

// Typed arrays and Uint8Arrays as plain arrays, for comparison and JSON.
function plain(v) {
  if (ArrayBuffer.isView(v)) return Array.from(v);
  if (Array.isArray(v)) return v.map(plain);
  if (v !== null && typeof v === "object") {
    const o = {};
    for (const k of Object.keys(v)) o[k] = plain(v[k]);
    return o;
  }
  return v;
}

function diff(path, want, got) {
  if (Array.isArray(want)) {
    if (!Array.isArray(got)) return `${path}: expected an array, got ${JSON.stringify(got)}`;
    if (want.length !== got.length) return `${path}: length ${got.length}, expected ${want.length}`;
    for (let i = 0; i < want.length; ++i) {
      const d = diff(`${path}[${i}]`, want[i], got[i]);
      if (d) return d;
    }
    return null;
  }
  if (want !== null && typeof want === "object") {
    if (got === null || typeof got !== "object") return `${path}: expected an object`;
    const wk = Object.keys(want).sort().join(","), gk = Object.keys(got).sort().join(",");
    if (wk !== gk) return `${path}: fields {${gk}}, expected {${wk}}`;
    for (const k of Object.keys(want)) {
      const d = diff(`${path}.${k}`, want[k], got[k]);
      if (d) return d;
    }
    return null;
  }
  return want === got ? null : `${path}: ${JSON.stringify(got)}, expected ${JSON.stringify(want)}`;
}

function toHex(bytes) { return Buffer.from(bytes).toString("hex"); }
function fromHex(hex) { return new Uint8Array(Buffer.from(hex, "hex")); }

function gen(outFile, types) {
  const cases = [];
  for (const type of types) {
    // The layouts (fields, not constants) must agree between the distributions we claim.
    const layout = (d) =>
      JSON.stringify(definitions(d, type).map((x) => x.definitions.filter((f) => !f.isConstant)));
    const [a, b] = DISTROS.map(layout);
    if (a !== b) throw new Error(`${type}: Humble and Jazzy definitions differ`);
    const defs = definitions("ros2jazzy", type);
    for (const filled of [true, false]) {
      const value = generate(defs, undefined, filled, { n: filled ? 0 : 500 });
      const bytes = new MessageWriter(defs).writeMessage(value);
      cases.push({ type, filled, value, hex: toHex(bytes) });
    }
  }
  fs.writeFileSync(outFile, JSON.stringify({ cases }, null, 1));
  console.log(`ros2_codec: ${cases.length} cases of ${types.length} types written to ${outFile}`);
}

function check(inFile) {
  const { cases } = JSON.parse(fs.readFileSync(inFile, "utf8"));
  let bad = 0;
  for (const c of cases) {
    const reader = new MessageReader(definitions("ros2jazzy", c.type));
    let problem = null;
    try {
      const got = plain(reader.readMessage(fromHex(c.hex)));
      problem = diff(c.type, c.value, got);
      // Every byte belongs to the message but the padding the encapsulation options declare
      // (low two bits: zeros appended to a multiple of 4, as Cyclone writes).
      const bytes = fromHex(c.hex);
      const padding = bytes[3] & 3;
      if (!problem && reader.lastReadByteLength() !== bytes.length - padding) {
        problem = `${c.type}: ${bytes.length} bytes with ${padding} of padding, ` +
          `${reader.lastReadByteLength()} read`;
      }
    } catch (e) {
      problem = `${c.type}: ${e.message}`;
    }
    if (problem) {
      ++bad;
      console.log(`MISMATCH ${problem} (hex ${c.hex})`);
    }
  }
  console.log(`ros2_codec: ${cases.length - bad} of ${cases.length} cases decode to their values`);
  process.exit(bad === 0 && cases.length > 0 ? 0 : 1);
}

const [cmd, file, ...rest] = process.argv.slice(2);
if (cmd === "gen" && file && rest.length > 0) gen(file, rest);
else if (cmd === "check" && file) check(file);
else {
  console.error("usage: ros2_codec.js gen OUT.json TYPE... | check IN.json");
  process.exit(2);
}
